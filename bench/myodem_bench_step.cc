// myodem_bench_step: times N lattice steps (clear forces + BondSpring kernel +
// symplectic Euler) on one core and prints one line
//   bond_updates_per_second=<x> nbonds=<n> steps=<s> elements=<e> loop_time_s=<t>
//   kernel_bond_updates_per_second=<y> kernel_time_s=<tk>
// bond_updates_per_second counts the whole step (as LAMMPS's "Loop time");
// kernel_* the spring kernel alone (as LAMMPS's "Bond" line).
//
//   myodem_bench_step --nx 25 --ny 20 --nz 20 --steps 10000 [--morton]
//                     [--speed 1e-3] [--kernel shipped|blocked|baseline|reference]
//   myodem_bench_step --nx 25 --ny 20 --nz 20 --write-lammps lattice.data
//
// --write-lammps writes the same lattice (and initial velocities) as a LAMMPS
// data file and exits, so that bench/lammps_compare.py runs LAMMPS on exactly
// the lattice timed here.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <iterator>
#include <string>

#include "lattice.h"
#include "step.h"

namespace {

using Clock = std::chrono::steady_clock;

struct Timing {
  double loop_s = 0.0;    // whole loop
  double kernel_s = 0.0;  // spring kernel alone
};

template <myodem::bench::SpringKernel Kernel>
Timing timed_run(myodem::bench::Lattice& L, long long steps, long long warmup,
                 double dt) {
  for (long long s = 0; s < warmup; ++s) myodem::bench::step<Kernel>(L, dt);
  // the clock is read around the kernel each step: 2 reads (~25 ns each) per
  // step of ~0.3 ms or more, under 0.02% of it
  Clock::duration kernel{};
  const auto start = Clock::now();
  for (long long s = 0; s < steps; ++s) {
    myodem::bench::clear_forces(L);
    const auto k0 = Clock::now();
    myodem::bench::spring_forces<Kernel>(L);
    kernel += Clock::now() - k0;
    myodem::bench::integrate(L, dt);
  }
  Timing t;
  t.loop_s = std::chrono::duration<double>(Clock::now() - start).count();
  t.kernel_s = std::chrono::duration<double>(kernel).count();
  return t;
}

template <std::size_t K = 0>
Timing run_kernel(const std::string& name, myodem::bench::Lattice& L,
                  long long steps, long long warmup, double dt) {
  if constexpr (K < std::size(myodem::bench::kKernels)) {
    if (name == myodem::bench::kKernels[K].name)
      return timed_run<myodem::bench::kKernels[K].kernel>(L, steps, warmup, dt);
    return run_kernel<K + 1>(name, L, steps, warmup, dt);
  } else {
    std::fprintf(stderr, "myodem_bench_step: unknown --kernel '%s' (shipped, "
                 "blocked, baseline, reference)\n", name.c_str());
    std::exit(2);
  }
}

void usage() {
  std::fprintf(stderr,
               "usage: myodem_bench_step [--nx N] [--ny N] [--nz N] [--steps N] "
               "[--warmup N] [--dt S] [--speed M_PER_S] [--morton] [--kernel NAME]\n"
               "       [--write-lammps FILE]\n"
               "  --speed: initial velocity components uniform in +-speed (default 1e-3 m/s);\n"
               "           0 leaves every bond at its rest length\n"
               "  --kernel: shipped (plugins/BondSpring's packed kernel, default), blocked\n"
               "            (the previous blocked two-pass kernel), baseline (blocked without\n"
               "            AVX2) or reference (the plain loop)\n");
}

long long to_int(const char* text, const char* option) {
  char* end = nullptr;
  const long long v = std::strtoll(text, &end, 10);
  if (end == text || *end != '\0' || v < 1) {
    std::fprintf(stderr, "myodem_bench_step: %s: expected an integer >= 1, got '%s'\n",
                 option, text);
    std::exit(2);
  }
  return v;
}

double to_real(const char* text, const char* option, bool zero_allowed = false) {
  char* end = nullptr;
  const double v = std::strtod(text, &end);
  if (end == text || *end != '\0' || !(v > 0.0 || (zero_allowed && v == 0.0))) {
    std::fprintf(stderr, "myodem_bench_step: %s: expected a number %s 0, got '%s'\n",
                 option, zero_allowed ? ">=" : ">", text);
    std::exit(2);
  }
  return v;
}

}  // namespace

int main(int argc, char** argv) {
  myodem::bench::LatticeOptions o;
  long long steps = 10000, warmup = 200;
  double dt = 1e-6;
  std::string lammps_file, kernel_name = "shipped";
  for (int a = 1; a < argc; ++a) {
    const char* arg = argv[a];
    const bool has_value = a + 1 < argc;
    if (!std::strcmp(arg, "--morton")) {
      o.morton = true;
    } else if (!std::strcmp(arg, "-h") || !std::strcmp(arg, "--help")) {
      usage();
      return 0;
    } else if (has_value && !std::strcmp(arg, "--nx")) {
      o.nx = static_cast<int>(to_int(argv[++a], arg));
    } else if (has_value && !std::strcmp(arg, "--ny")) {
      o.ny = static_cast<int>(to_int(argv[++a], arg));
    } else if (has_value && !std::strcmp(arg, "--nz")) {
      o.nz = static_cast<int>(to_int(argv[++a], arg));
    } else if (has_value && !std::strcmp(arg, "--steps")) {
      steps = to_int(argv[++a], arg);
    } else if (has_value && !std::strcmp(arg, "--warmup")) {
      warmup = to_int(argv[++a], arg);
    } else if (has_value && !std::strcmp(arg, "--dt")) {
      dt = to_real(argv[++a], arg);
    } else if (has_value && !std::strcmp(arg, "--speed")) {
      o.initial_speed = to_real(argv[++a], arg, true);
    } else if (has_value && !std::strcmp(arg, "--kernel")) {
      kernel_name = argv[++a];
    } else if (has_value && !std::strcmp(arg, "--write-lammps")) {
      lammps_file = argv[++a];
    } else {
      std::fprintf(stderr, "myodem_bench_step: unknown or incomplete option '%s'\n", arg);
      usage();
      return 2;
    }
  }

  try {
    myodem::bench::Lattice L = myodem::bench::make_lattice(o);
    if (!lammps_file.empty()) {
      myodem::bench::write_lammps_data(L, lammps_file);
      std::printf("wrote %s: elements=%zu nbonds=%zu spacing=%.17g mass=%.17g K1=%.17g "
                  "K2=%.17g\n",
                  lammps_file.c_str(), L.size(), L.bond_count(), o.spacing_m, L.mass,
                  myodem::bench::bond_coeff_K(L, 1), myodem::bench::bond_coeff_K(L, 2));
      return 0;
    }
    myodem::bench::prepare_packed(L);  // the shipped kernel's layout, not timed
    const Timing t = run_kernel(kernel_name, L, steps, warmup, dt);
    const double loop_s = t.loop_s, kernel_s = t.kernel_s;
    const double updates = static_cast<double>(L.bond_count()) * static_cast<double>(steps);
    // a checksum of the final state, so the work cannot be optimised away and
    // a broken kernel (NaN) is visible
    double checksum = 0.0;
    for (std::size_t i = 0; i < L.size(); ++i) checksum += L.px[i] + L.py[i] + L.pz[i];
    std::printf(
        "bond_updates_per_second=%.6g nbonds=%zu steps=%lld elements=%zu "
        "loop_time_s=%.6g kernel_bond_updates_per_second=%.6g kernel_time_s=%.6g "
        "morton=%d kernel=%s checksum=%.12g\n",
        updates / loop_s, L.bond_count(), steps, L.size(), loop_s, updates / kernel_s,
        kernel_s, o.morton ? 1 : 0, kernel_name.c_str(), checksum);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "myodem_bench_step: %s\n", e.what());
    return 1;
  }
  return 0;
}
