// The run: build steps, then time loops of named, timed phases.
#include "simulation.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <sstream>

#include "integrator.h"

namespace myodem {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

const char* host_phase_name(HostPhase phase) {
  switch (phase) {
    case HostPhase::kBuild: return "build";
    case HostPhase::kInit: return "init";
    case HostPhase::kBeginStep: return "begin_step";
    case HostPhase::kClearForces: return "clear_forces";
    case HostPhase::kContacts: return "contacts";
    case HostPhase::kPreForce: return "pre_force";
    case HostPhase::kForce: return "force";
    case HostPhase::kPostForce: return "post_force";
    case HostPhase::kIntegrate: return "integrate";
    case HostPhase::kEndOfStep: return "end_of_step";
    case HostPhase::kChecks: return "checks";
    case HostPhase::kCount: break;
  }
  return "?";
}

const char* phase_name(Phase phase) {
  switch (phase) {
    case kBuild: return "build";
    case kBeginStep: return "begin_step";
    case kPreForce: return "pre_force";
    case kForce: return "force";
    case kPostForce: return "post_force";
    case kEndOfStep: return "end_of_step";
  }
  return "?";
}

Simulation::Simulation(Experiment& experiment, RunOptions options)
    : experiment_(experiment),
      options_(std::move(options)),
      context_{model_, contacts_},
      progress_(options_.progress, options_.terminal) {
  context_.run_dir = options_.run_dir;
  context_.threads = std::max(1, options_.threads);
  record_.threads = context_.threads;
  // the host's own quantities
  model_.publish({"time", "s", "simulated time", [this] { return context_.time; }});
  model_.publish({"step", "1", "time steps done", [this] { return static_cast<double>(context_.step); }});
  model_.publish({"kinetic_energy", "J", "kinetic energy of the free elements", [this] { return model_.kinetic_energy(); }});
  model_.publish({"elastic_energy", "J", "energy stored in the bonds and contacts", [this] { return model_.elastic_energy(); }});
  model_.publish({"quasi_static", "1", "kinetic / elastic energy (small: quasi-static)", [this] {
                    const double elastic = model_.elastic_energy();
                    const double kinetic = model_.kinetic_energy();
                    return elastic > 0 ? kinetic / elastic : (kinetic > 0 ? INFINITY : 0.0);
                  }});
  record_.timing_sample_every = options_.profile ? 1 : 64;
}

Simulation::~Simulation() = default;

void Simulation::write_run_json() {
  if (options_.run_dir.empty()) return;
  record_.ode_collide_calls = contacts_.collide_calls();
  record_.contact_refreshes = contacts_.refreshes();
  record_.contact_candidates = contacts_.size();
  record_.contact_memory_bytes = contacts_.memory_bytes();
  myodem::write_run_json(options_.run_dir / "run.json", experiment_, options_, record_);
}

void Simulation::record_step_end(StepRecord& rec) {
  rec.end_time = context_.time;
  for (const auto& name : model_.quantity_names()) rec.quantities[name] = model_.quantity(name).value();
}

void Simulation::finish_plugins(const std::vector<std::size_t>& which) {
  for (std::size_t index : which) {
    auto& instance = *experiment_.instances[index];
    if (instance.initialised) instance.plugin->finish(context_);
  }
}

void Simulation::run_build_step(std::size_t index) {
  const StepSpec& step = experiment_.steps[index];
  StepRecord rec;
  rec.label = step.label;
  rec.start_time = context_.time;
  context_.step_label = step.label;
  const auto t0 = Clock::now();
  for (std::size_t i : step.active) {
    auto& instance = *experiment_.instances[i];
    try {
      instance.plugin->build(context_);
    } catch (const Error& e) {
      throw Error(experiment_.file.string() + ":" + std::to_string(instance.line) + ": <" + instance.name() +
                  ">: " + e.what());
    }
  }
  record_.phase_seconds[static_cast<int>(HostPhase::kBuild)] += std::chrono::duration<double>(Clock::now() - t0).count();
  rec.wall_seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  record_step_end(rec);
  record_.steps.push_back(rec);
  record_.elements = model_.element_count();
  record_.bonds = 0;
  record_.bonds_per_family.clear();
  for (const auto& name : model_.bond_family_names()) {
    record_.bonds_per_family[name] = model_.find_bond_family(name).size();
    record_.bonds += model_.find_bond_family(name).size();
  }
}

void Simulation::check_state(const StepSpec& step) {
  const State& s = model_.state();
  const double dt = context_.dt;
  long long worst = -1;
  double worst_ratio = 0.0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const double v2 = s.vx[i] * s.vx[i] + s.vy[i] * s.vy[i] + s.vz[i] * s.vz[i];
    if (!std::isfinite(s.px[i] + s.py[i] + s.pz[i] + v2)) {
      record_.failed_element = static_cast<long long>(i);
      throw RunFailure("NaN or infinite position/velocity of element " + std::to_string(i) + " in step '" +
                       step.label + "' at time step " + std::to_string(context_.step) + " (t = " +
                       std::to_string(context_.time) + " s)");
    }
    if (s.prescribed[i]) continue;
    // moving more than half its radius in one time step: the explicit scheme
    // has run away (energy grows without bound)
    const double ratio = std::sqrt(v2) * dt / s.radius[i];
    if (ratio > worst_ratio) {
      worst_ratio = ratio;
      worst = static_cast<long long>(i);
    }
  }
  if (worst_ratio > 0.5) {
    record_.failed_element = worst;
    std::ostringstream msg;
    msg << "runaway energy: element " << worst << " moves " << worst_ratio
        << " radius per time step (kinetic energy " << model_.kinetic_energy() << " J) in step '" << step.label
        << "' at time step " << context_.step << " (t = " << context_.time
        << " s); reduce time_step or safety_factor, or add damping";
    throw RunFailure(msg.str());
  }
}

void Simulation::run_time_step(std::size_t index) {
  const StepSpec& step = experiment_.steps[index];
  StepRecord rec;
  rec.label = step.label;
  rec.timed = true;
  rec.start_time = context_.time;
  context_.step_label = step.label;
  context_.step_start = context_.time;
  context_.step_duration = step.duration;
  auto& seconds = record_.phase_seconds;
  const auto wall0 = Clock::now();

  // init the plugins that start here, then build the phase lists once
  std::vector<Plugin*> begin, pre, force, post, end;
  for (std::size_t i : step.active) {
    auto& instance = *experiment_.instances[i];
    if (!instance.initialised) {
      const auto t0 = Clock::now();
      try {
        instance.plugin->init(context_);
      } catch (const Error& e) {
        throw Error(experiment_.file.string() + ":" + std::to_string(instance.line) + ": <" + instance.name() +
                    ">: " + e.what());
      }
      instance.initialised = true;
      seconds[static_cast<int>(HostPhase::kInit)] += std::chrono::duration<double>(Clock::now() - t0).count();
    }
    const PhaseMask m = instance.descriptor->phases;
    if (m & kBeginStep) begin.push_back(instance.plugin.get());
    if (m & kPreForce) pre.push_back(instance.plugin.get());
    if (m & kForce) force.push_back(instance.plugin.get());
    if (m & kPostForce) post.push_back(instance.plugin.get());
    if (m & kEndOfStep) end.push_back(instance.plugin.get());
  }
  State& s = model_.state();
  std::vector<Index> prescribed;
  for (std::size_t i = 0; i < s.size(); ++i)
    if (s.prescribed[i]) prescribed.push_back(static_cast<Index>(i));

  // time step
  double dt = step.time_step;
  if (step.auto_time_step) {
    std::vector<double> k(s.size(), 0.0);
    for (std::size_t i : step.active) experiment_.instances[i]->plugin->add_stiffness(model_, k);
    dt = stable_time_step(s, k, step.safety_factor);
    if (!(dt > 0))
      throw Error(experiment_.file.string() + ":" + std::to_string(step.line) + ": <Step>: attribute 'time_step': "
                  "'auto' needs springs: no plugin of step '" + step.label + "' adds stiffness; give a time_step");
  }
  const auto nsteps = static_cast<std::uint64_t>(std::ceil(step.duration / dt - 1e-9));
  dt = step.duration / static_cast<double>(nsteps);
  context_.dt = dt;
  rec.time_step = dt;
  rec.auto_time_step = step.auto_time_step;
  if (contacts_.enabled()) contacts_.refresh(model_);

  const int sample_every = record_.timing_sample_every;
  const double t_start = context_.time;
  progress_.begin(step.label, nsteps, t_start, step.duration);
  for (std::uint64_t n = 0; n < nsteps; ++n) {
    const bool timed = (context_.step % sample_every) == 0;
    auto mark = timed ? Clock::now() : Clock::time_point{};
    auto lap = [&](HostPhase phase) {
      if (!timed) return;
      const auto now = Clock::now();
      seconds[static_cast<int>(phase)] += std::chrono::duration<double>(now - mark).count() * sample_every;
      mark = now;
    };
    for (Plugin* p : begin) p->begin_step(context_);
    lap(HostPhase::kBeginStep);
    clear_forces(s, context_.threads);
    lap(HostPhase::kClearForces);
    contacts_.update(model_);
    lap(HostPhase::kContacts);
    for (Plugin* p : pre) p->pre_force(context_);
    lap(HostPhase::kPreForce);
    for (Plugin* p : force) p->force(context_);
    lap(HostPhase::kForce);
    for (Plugin* p : post) p->post_force(context_);
    lap(HostPhase::kPostForce);
    integrate_symplectic_euler(s, dt, step.damping, prescribed, context_.threads);
    ++context_.step;
    // exact step ends, no drift from summing dt
    context_.time = t_start + step.duration * (static_cast<double>(n + 1) / static_cast<double>(nsteps));
    lap(HostPhase::kIntegrate);
    for (Plugin* p : end) p->end_of_step(context_);
    lap(HostPhase::kEndOfStep);
    // every check_every steps, at the last one, and early on at steps
    // 1, 2, 4, 8, ... (a far too large time step shows at once)
    const std::uint64_t done = context_.step;
    if (done % experiment_.check_every == 0 || n + 1 == nsteps ||
        (done < static_cast<std::uint64_t>(experiment_.check_every) && (done & (done - 1)) == 0))
      check_state(step);
    lap(HostPhase::kChecks);
    progress_.tick(n + 1, context_.time);
    if (context_.stop_requested) break;
  }
  progress_.end(nsteps, context_.time);
  rec.steps = nsteps;
  record_.total_steps += nsteps;
  rec.wall_seconds = std::chrono::duration<double>(Clock::now() - wall0).count();
  record_step_end(rec);
  record_.steps.push_back(rec);
}

const RunRecord& Simulation::run() {
  const auto wall0 = Clock::now();
  if (!options_.run_dir.empty()) {
    std::ofstream copy(options_.run_dir / "experiment.xml");
    copy << experiment_.document_as_run;
    record_.outputs.push_back("experiment.xml");
  }
  write_run_json();
  std::size_t current = 0;
  try {
    for (current = 0; current < experiment_.steps.size(); ++current) {
      if (experiment_.steps[current].timed) run_time_step(current);
      else run_build_step(current);
      finish_plugins(experiment_.steps[current].finishing);
      record_.wall_seconds = std::chrono::duration<double>(Clock::now() - wall0).count();
      write_run_json();
    }
    record_.status = "completed";
  } catch (const Error& e) {
    record_.status = "failed";
    record_.message = e.what();
    if (current < experiment_.steps.size()) record_.failed_step = experiment_.steps[current].label;
    record_.failed_at_step = context_.step;
    record_.failed_at_time = context_.time;
    // keep what the sensors have: let every started plugin close its files
    for (std::size_t s = current; s < experiment_.steps.size(); ++s) {
      try {
        finish_plugins(experiment_.steps[s].finishing);
      } catch (const Error&) {
      }
    }
  }
  record_.wall_seconds = std::chrono::duration<double>(Clock::now() - wall0).count();
  if (!options_.run_dir.empty()) {
    std::error_code ec;
    for (const auto& entry : fs::directory_iterator(options_.run_dir, ec)) {
      const std::string name = entry.path().filename().string();
      if (std::find(record_.outputs.begin(), record_.outputs.end(), name) == record_.outputs.end() && name != "run.json")
        record_.outputs.push_back(name);
    }
    std::sort(record_.outputs.begin(), record_.outputs.end());
  }
  write_run_json();
  return record_;
}

std::string Simulation::profile_table() const {
  std::ostringstream out;
  double total = 0.0;
  for (double v : record_.phase_seconds) total += v;
  out << "phase          seconds      share   per step\n";
  for (int p = 0; p < static_cast<int>(HostPhase::kCount); ++p) {
    const double v = record_.phase_seconds[p];
    char line[128];
    std::snprintf(line, sizeof line, "%-13s %9.4f   %6.2f%%   %s\n", host_phase_name(static_cast<HostPhase>(p)), v,
                  total > 0 ? 100.0 * v / total : 0.0,
                  (p >= static_cast<int>(HostPhase::kBeginStep) && record_.total_steps)
                      ? (std::to_string(1e9 * v / record_.total_steps).substr(0, 8) + " ns").c_str()
                      : "");
    out << line;
  }
  char line[160];
  std::snprintf(line, sizeof line, "total         %9.4f s, %llu time steps; ODE collide calls %llu (%llu refreshes)\n",
                total, static_cast<unsigned long long>(record_.total_steps),
                static_cast<unsigned long long>(record_.ode_collide_calls),
                static_cast<unsigned long long>(record_.contact_refreshes));
  out << line;
  if (record_.timing_sample_every > 1)
    out << "(time steps timed 1 in " << record_.timing_sample_every << "; --profile times all)\n";
  return out.str();
}

}  // namespace myodem
