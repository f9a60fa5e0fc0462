// The pennate muscle-tendon complex of BuildPennateMTC, as plain arrays.
//
// Header-only and free of the SDK (like BuildLattice/lattice_grid.h), so that
// the plugin and the tests build exactly the same elements and bonds.
// README.md describes the construction; in short (lengths in units of the
// spacing s = 2 * element_radius):
//
//   - axis z, pennation plane x-z, fiber layers stacked along y;
//   - the muscle belly is the planimetric (Woittiez) parallelogram: the
//     bottom aponeurosis runs up the -x side, the top one down the +x side,
//     fibers are straight chains of spheres at the pennation angle between
//     them, all parallel, direction d = (sin a, 0, cos a);
//   - each tendon is a cubic lattice: its free part (tendon_length x
//     tendon_width) outside the muscle, the aponeurosis (aponeurosis_layers
//     columns) along its side of the muscle, and a wedge that fills the
//     space under the first fiber within the tendon's width (the tendon
//     entering the muscle from below); the top tendon is the bottom one
//     turned by 180 degrees about the y axis through the muscle's centre;
//   - finger-like insertions: in a checkerboard of the fiber cross-section
//     ((chain + layer) even) the first and last finger_length elements of a
//     chain are tendon, so half the fibers end between tendon fingers;
//   - epimysium: a sheet of elements on each y face covering the whole
//     muscle belly, and a row of elements along each oblique face (parallel
//     to the first and to the last fiber of the layers).
//
// make_plan() is analytic and cheap (the plugin calls it in its constructor
// to refuse impossible parameters before anything runs); make_layout()
// builds the elements, numbers them along a Morton curve (or by structure:
// Config::structured_numbering) and finds the bonds.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <numeric>
#include <stdexcept>
#include <string>
#include <vector>

namespace myodem::pennate {

inline constexpr double kPi = 3.141592653589793238462643383279502884;
// tolerance on lengths, relative to the spacing
inline constexpr double kTol = 1e-9;

struct Config {
  long long fibers = 400;
  double pennation_angle_deg = 20.0;  // fiber direction vs the MTC axis z
  double element_radius = 0.3e-3;     // m
  double muscle_length = 0.134;       // m
  double muscle_width = 0.0121;       // m, along x
  double tendon_length = 0.0134;      // m, free part of each tendon
  double tendon_width = 0.0067;       // m, along x
  long long layers = 0;               // fiber layers along y, 0 = auto
  int aponeurosis_layers = 2;         // columns of the aponeurosis
  int finger_length = 2;              // tendon elements of a long finger
  double ecm_cutoff = 1.75;           // x spacing
  double ecm_axial_cutoff = 2.25;     // x spacing
  double ecm_axial_angle_deg = 30.0;  // cone around the fiber direction
  double link_cutoff = 1.5;           // x spacing: mtj, epimysium links
  // element order: false, along a Morton curve of the cells; true, by
  // structure: in each layer its chains (fiber and fingers) one after the
  // other, each bottom to top, then the tendon lattices row by row, then
  // the epimysium (most bonds then join e to e + a constant offset)
  bool structured_numbering = false;
  // with structured_numbering: the layers cut into this many slabs of
  // consecutive layers (1-4), numbered one slab after the other, each as
  // above. With as many slabs as threads every spring family has about its
  // share of springs in each thread's element range (the host splits the
  // elements into equal ranges), so each core mostly writes the forces it
  // integrates (the paper-resolution pennate MTC on 2 threads: 0.41 ms a
  // step against 0.52 with one slab; bench/README.md)
  int numbering_slabs = 1;
};

// An impossible configuration; param() names the parameter to change.
class LayoutError : public std::invalid_argument {
 public:
  LayoutError(std::string param, const std::string& why)
      : std::invalid_argument(why), param_(std::move(param)) {}
  const std::string& param() const { return param_; }

 private:
  std::string param_;
};

// The bond families, in this order in Layout::families.
inline constexpr int kFamilyCount = 7;
inline constexpr const char* kFamilyNames[kFamilyCount] = {
    "fiber", "tendon", "mtj", "ecm", "ecm_axial", "epimysium", "tendon_epimysium"};
enum FamilyId { kFiber, kTendonFamily, kMtj, kEcm, kEcmAxial, kEpimysiumFamily, kTendonEpimysium };

// The analytic part of the layout, lengths in m.
struct Plan {
  double spacing = 0.0;       // s = 2r, also the distance between fiber elements
  double sin_a = 0.0, cos_a = 0.0;
  int tendon_columns = 0;     // lattice columns of a tendon (x)
  int free_rows = 0;          // lattice rows of a free tendon (z < 0)
  double z_lo = 0.0;          // first lattice row inside the muscle = lowest fiber start
  int chain_elements = 0;     // elements of a chain (fingers + fiber)
  double chain_dx = 0.0;      // x extent of a chain (m)
  double chain_dz = 0.0;      // z extent of a chain (m)
  double min_pitch = 0.0;     // closest z distance between fiber starts (perp. distance s)
  long long capacity = 0;     // fibers that fit in one layer
  long long max_layers = 0;   // auto layers: fiber bundle at most as deep as the muscle is wide
  int layers = 0;             // fiber layers along y
  std::vector<int> per_layer; // fibers of each layer
};

namespace detail {

inline std::string num(double v) {
  char b[48];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}
inline std::string mm(double v) { return num(v * 1e3) + " mm"; }
inline double sq(double v) { return v * v; }

// elements of a chain across `span` (distance between the first and last
// possible centre along x) at angle a
inline long long chain_count(double span, double s, double sin_a) {
  if (span < -kTol * s) return 0;
  return static_cast<long long>(std::floor(std::max(span, 0.0) / (s * sin_a) + kTol)) + 1;
}

}  // namespace detail

// Checks the configuration and computes the plan; throws LayoutError.
inline Plan make_plan(const Config& c) {
  using detail::mm;
  using detail::num;
  if (c.fibers < 1)
    throw LayoutError("fibers", "must be >= 1, got " + std::to_string(c.fibers));
  if (!(c.pennation_angle_deg > 0.0 && c.pennation_angle_deg < 90.0))
    throw LayoutError("pennation_angle",
                      "must be in (0, 90) degrees, got " + num(c.pennation_angle_deg));
  const struct {
    const char* name;
    double v;
  } lengths[] = {{"element_radius", c.element_radius}, {"muscle_length", c.muscle_length},
                 {"muscle_width", c.muscle_width},     {"tendon_length", c.tendon_length},
                 {"tendon_width", c.tendon_width}};
  for (const auto& l : lengths)
    if (!(l.v > 0.0) || !std::isfinite(l.v))
      throw LayoutError(l.name, "must be > 0, got " + num(l.v));
  if (c.tendon_width > c.muscle_width)
    throw LayoutError("tendon_width", "the tendon (" + mm(c.tendon_width) +
                                          ") is wider than the muscle (muscle_width " +
                                          mm(c.muscle_width) + ")");
  if (c.aponeurosis_layers < 1)
    throw LayoutError("aponeurosis_layers",
                      "must be >= 1, got " + std::to_string(c.aponeurosis_layers));
  if (c.finger_length < 0)
    throw LayoutError("finger_length", "must be >= 0, got " + std::to_string(c.finger_length));
  if (c.layers < 0) throw LayoutError("layers", "must be >= 0, got " + std::to_string(c.layers));
  if (!(c.ecm_cutoff >= 1.0 && c.ecm_cutoff <= 3.0))
    throw LayoutError("ecm_cutoff", "must be in [1, 3] (x 2 element_radius), got " + num(c.ecm_cutoff));
  if (!(c.ecm_axial_cutoff >= 1.0 && c.ecm_axial_cutoff <= 4.0))
    throw LayoutError("ecm_axial_cutoff",
                      "must be in [1, 4] (x 2 element_radius), got " + num(c.ecm_axial_cutoff));
  if (!(c.ecm_axial_angle_deg >= 0.0 && c.ecm_axial_angle_deg <= 90.0))
    throw LayoutError("ecm_axial_angle", "must be in [0, 90] degrees, got " + num(c.ecm_axial_angle_deg));
  if (!(c.link_cutoff >= 1.2 && c.link_cutoff <= 3.0))
    throw LayoutError("link_cutoff",
                      "must be in [1.2, 3] (x 2 element_radius), got " + num(c.link_cutoff));

  Plan p;
  const double r = c.element_radius, s = 2.0 * r;
  const double a = c.pennation_angle_deg * kPi / 180.0;
  p.spacing = s;
  p.sin_a = std::sin(a);
  p.cos_a = std::cos(a);

  // tendons: columns across tendon_width, rows along tendon_length
  if (c.tendon_width < s * (1.0 - kTol))
    throw LayoutError("element_radius", "too large: an element (diameter " + mm(s) +
                                            ") is wider than the tendon (tendon_width " +
                                            mm(c.tendon_width) + ")");
  if (c.tendon_length < s * (1.0 - kTol))
    throw LayoutError("element_radius", "too large: an element (diameter " + mm(s) +
                                            ") is longer than the free tendon (tendon_length " +
                                            mm(c.tendon_length) + ")");
  p.tendon_columns = static_cast<int>(std::floor((c.tendon_width - s) / s + kTol)) + 1;
  // rows z_j = -tendon_length + r + j s; the free ones are below z = 0
  p.free_rows = static_cast<int>(std::ceil((c.tendon_length - r) / s - kTol));
  p.z_lo = -c.tendon_length + r + p.free_rows * s;

  // chains: between the two aponeuroses
  auto span_of = [&](int apo) { return c.muscle_width - s - 2.0 * apo * s; };
  const long long n_c = detail::chain_count(span_of(c.aponeurosis_layers), s, p.sin_a);
  const long long need = 2LL * c.finger_length + 2;  // at least one fiber spring
  if (n_c < need) {
    const long long bare = detail::chain_count(span_of(1), s, p.sin_a);
    std::string why = "at " + num(c.pennation_angle_deg) + " deg a chain across the muscle (muscle_width " +
                      mm(c.muscle_width) + ", " + std::to_string(c.aponeurosis_layers) +
                      " aponeurosis layers each side) has " + std::to_string(n_c) + " elements, fewer than the " +
                      std::to_string(need) + " needed by " + std::to_string(c.finger_length) +
                      "-element fingers at both ends and a fiber of at least 2 elements; give smaller elements, "
                      "fewer aponeurosis layers or shorter fingers (the tests' coarse model: element_radius 1 mm, "
                      "aponeurosis_layers 1, finger_length 1; in pennate_mtc.xml --set aponeurosis_layers=1 --set "
                      "finger_length=1)";
    if (bare < 2) throw LayoutError("element_radius", "too large: " + why);
    if (detail::chain_count(span_of(c.aponeurosis_layers), s, p.sin_a) < 2)
      throw LayoutError("aponeurosis_layers", why);
    throw LayoutError("finger_length", why);
  }
  if (p.tendon_columns < c.aponeurosis_layers)
    throw LayoutError("aponeurosis_layers",
                      std::to_string(c.aponeurosis_layers) + " aponeurosis columns do not fit in the tendon, which is " +
                          std::to_string(p.tendon_columns) + " elements wide");
  p.chain_elements = static_cast<int>(n_c);
  p.chain_dx = static_cast<double>(n_c - 1) * s * p.sin_a;
  p.chain_dz = static_cast<double>(n_c - 1) * s * p.cos_a;

  // fibers per layer: starts from z_lo to muscle_length - z_lo - chain_dz
  const double room = c.muscle_length - 2.0 * p.z_lo - p.chain_dz;
  if (room < -kTol * s) {
    // the smallest angle at which one fiber fits, for the message
    double fits = -1.0;
    for (double deg = c.pennation_angle_deg; deg < 90.0; deg += 0.01) {
      const double sa = std::sin(deg * kPi / 180.0), ca = std::cos(deg * kPi / 180.0);
      const long long n = detail::chain_count(span_of(c.aponeurosis_layers), s, sa);
      if (c.muscle_length - 2.0 * p.z_lo - static_cast<double>(n - 1) * s * ca >= 0.0) {
        fits = deg;
        break;
      }
    }
    throw LayoutError("pennation_angle",
                      "leaves no fiber: at " + num(c.pennation_angle_deg) + " deg a fiber crossing the muscle (" +
                          std::to_string(n_c) + " elements) rises " + mm(p.chain_dz) +
                          " along the axis, more than the muscle offers (" +
                          mm(c.muscle_length - 2.0 * p.z_lo) + ")" +
                          (fits > 0 ? "; the smallest angle that fits is " + num(std::ceil(fits * 100) / 100) + " deg"
                                    : std::string()));
  }
  p.min_pitch = s / p.sin_a;
  p.capacity = static_cast<long long>(std::floor(std::max(room, 0.0) / p.min_pitch + kTol)) + 1;
  p.max_layers = static_cast<long long>(std::floor(c.muscle_width / s + kTol));

  // layers along y
  const long long n = c.fibers;
  auto ceil_div = [](long long a_, long long b_) { return (a_ + b_ - 1) / b_; };
  long long n_y = 0;
  if (c.layers > 0) {
    if (c.layers > n)
      throw LayoutError("layers", std::to_string(c.layers) + " layers for " + std::to_string(n) +
                                      " fibers would leave a layer empty");
    if (ceil_div(n, c.layers) > p.capacity)
      throw LayoutError("layers", std::to_string(n) + " fibers in " + std::to_string(c.layers) +
                                      " layers put " + std::to_string(ceil_div(n, c.layers)) +
                                      " in a layer, but at most " + std::to_string(p.capacity) + " fit at " +
                                      num(c.pennation_angle_deg) + " deg; use at least " +
                                      std::to_string(ceil_div(n, p.capacity)) + " layers");
    n_y = c.layers;
  } else {
    const long long lo = std::max(ceil_div(n, p.capacity), std::min({2LL, n, p.max_layers}));
    if (lo > p.max_layers)
      throw LayoutError("fibers", "cannot fit " + std::to_string(n) + " fibers at " + num(c.pennation_angle_deg) +
                                      " deg: at most " + std::to_string(p.capacity) + " fibers of " +
                                      std::to_string(n_c) + " elements fit in a layer and at most " +
                                      std::to_string(p.max_layers) +
                                      " layers in a bundle as deep as the muscle is wide, i.e. " +
                                      std::to_string(p.capacity * p.max_layers) +
                                      " fibers (or set 'layers' to make it deeper)");
    // equal layers if that keeps at least 3/4 of the densest layer's fibers
    // (400 fibers: 20 x 20 at 10 deg, 8 x 50 at 20, 5 x 80 at 30, 4 x 100
    // at 40), else `lo` layers, the first ones with one fiber more
    const long long densest = ceil_div(n, lo);
    for (long long k = lo; k <= p.max_layers && n_y == 0; ++k)
      if (n % k == 0 && 4 * (n / k) >= 3 * densest) n_y = k;
    if (n_y == 0) n_y = lo;
  }
  p.layers = static_cast<int>(n_y);
  p.per_layer.assign(n_y, static_cast<int>(n / n_y));
  for (long long l = 0; l < n % n_y; ++l) ++p.per_layer[l];
  if (c.numbering_slabs < 1 || c.numbering_slabs > 4)
    throw LayoutError("numbering_slabs", "must be in [1, 4], got " + std::to_string(c.numbering_slabs));
  if (c.numbering_slabs > 1 && !c.structured_numbering)
    throw LayoutError("numbering_slabs", "applies to numbering=\"structured\" only (got " +
                                             std::to_string(c.numbering_slabs) + " slabs with the Morton numbering)");
  if (c.numbering_slabs > n_y)
    throw LayoutError("numbering_slabs", std::to_string(c.numbering_slabs) + " slabs for " + std::to_string(n_y) +
                                             " layers: at most one slab a layer");
  return p;
}

enum Role : std::uint8_t { kMuscle = 0, kTendon = 1, kEpimysium = 2 };

struct Family {
  std::vector<std::uint32_t> first, second;  // first < second, sorted
  std::size_t size() const { return first.size(); }
};

struct Layout {
  Plan plan;
  std::vector<double> x, y, z;     // element centres (m)
  std::vector<std::uint8_t> role;  // Role
  std::vector<std::int8_t> side;   // tendon: 0 bottom, 1 top; else -1
  std::vector<std::uint8_t> finger;  // tendon element of a finger
  std::vector<std::int32_t> fiber;   // muscle element: its fiber; else -1
  std::vector<std::vector<std::uint32_t>> fibers;  // muscle elements, bottom to top
  std::vector<std::uint32_t> grip_bottom, grip_top;  // end rows of the tendons
  Family families[kFamilyCount];
  std::size_t size() const { return x.size(); }
};

namespace detail {

// in-plane point of a layer
struct PlanePoint {
  double x, z;
  std::uint8_t kind;  // 0 chain element, 1 tendon lattice, 2 oblique epimysium
  std::int8_t side;   // lattice: 0 bottom, 1 top
  int chain, index;   // chain element: chain and position; lattice: column, row
  bool in_muscle;     // not a free tendon element
};

// points of a plane, hashed in cells of the spacing, for the clearance test
class PlaneHash {
 public:
  PlaneHash(double x0, double z0, double x1, double z1, double h)
      : x0_(x0), z0_(z0), h_(h),
        nx_(static_cast<int>((x1 - x0) / h) + 3), nz_(static_cast<int>((z1 - z0) / h) + 3),
        cells_(static_cast<std::size_t>(nx_) * nz_) {}
  void add(double x, double z) { cells_[cell(x, z)].push_back({x, z}); }
  // true if no point is closer than d
  bool clear(double x, double z, double d) const {
    const int cx = ix(x), cz = iz(z);
    const int reach = static_cast<int>(std::ceil(d / h_));
    for (int j = std::max(cz - reach, 0); j <= std::min(cz + reach, nz_ - 1); ++j)
      for (int i = std::max(cx - reach, 0); i <= std::min(cx + reach, nx_ - 1); ++i)
        for (const auto& q : cells_[static_cast<std::size_t>(j) * nx_ + i])
          if (sq(q[0] - x) + sq(q[1] - z) < d * d) return false;
    return true;
  }

 private:
  int ix(double x) const { return std::clamp(static_cast<int>(std::floor((x - x0_) / h_)) + 1, 0, nx_ - 1); }
  int iz(double z) const { return std::clamp(static_cast<int>(std::floor((z - z0_) / h_)) + 1, 0, nz_ - 1); }
  std::size_t cell(double x, double z) const { return static_cast<std::size_t>(iz(z)) * nx_ + ix(x); }
  double x0_, z0_, h_;
  int nx_, nz_;
  std::vector<std::vector<std::array<double, 2>>> cells_;
};

// The in-plane pattern of a layer of `count` fibers.
inline std::vector<PlanePoint> layer_pattern(const Config& c, const Plan& p, int count) {
  const double r = c.element_radius, s = p.spacing;
  const double W = c.muscle_width, L = c.muscle_length;
  const int n_c = p.chain_elements;
  const double x0 = -0.5 * p.chain_dx;  // chains centred across the width
  const double clearance = s * (1.0 - kTol);
  std::vector<PlanePoint> pts;
  PlaneHash hash(-0.5 * W - s, -c.tendon_length - s, 0.5 * W + s, L + c.tendon_length + s, s);
  auto accept = [&](const PlanePoint& q) {
    pts.push_back(q);
    hash.add(q.x, q.z);
  };

  // chains, starts evenly spread from z_lo to L - z_lo - chain_dz
  std::vector<double> start(count);
  if (count == 1) {
    start[0] = 0.5 * (L - p.chain_dz);
  } else {
    const double pitch = (L - 2.0 * p.z_lo - p.chain_dz) / (count - 1);
    for (int k = 0; k < count; ++k) start[k] = p.z_lo + k * pitch;
  }
  for (int k = 0; k < count; ++k)
    for (int i = 0; i < n_c; ++i)
      accept({x0 + i * s * p.sin_a, start[k] + i * s * p.cos_a, 0, -1, k, i, true});

  // bottom tendon lattice: free rows, aponeurosis up to one spacing past the
  // last fiber start, wedge under the first fiber
  const int n_t = p.tendon_columns;
  const double apo_top = start.back() + s;
  const double cot = p.cos_a / p.sin_a;
  int rows = p.free_rows;
  while (-c.tendon_length + r + rows * s <= apo_top + kTol * s) ++rows;
  std::vector<std::uint8_t> keep(static_cast<std::size_t>(rows) * n_t, 0);
  auto col_x = [&](int i) { return -0.5 * W + r + i * s; };
  auto row_z = [&](int j) { return -c.tendon_length + r + j * s; };
  for (int j = 0; j < rows; ++j)
    for (int i = 0; i < n_t; ++i) {
      const double x = col_x(i), z = row_z(j);
      bool k = j < p.free_rows;
      if (!k) {
        const bool region = i < c.aponeurosis_layers ? z <= apo_top + kTol * s
                                                     : z < start[0] + (x - x0) * cot - kTol * s;
        k = region && hash.clear(x, z, clearance);
      }
      keep[static_cast<std::size_t>(j) * n_t + i] = k;
    }
  // only what is connected to the free part through lattice faces
  auto connected = [&](std::vector<std::uint8_t>& mask) {
    std::vector<std::uint8_t> seen(mask.size(), 0);
    std::vector<int> stack;
    for (int j = 0; j < p.free_rows; ++j)
      for (int i = 0; i < n_t; ++i)
        if (mask[j * n_t + i]) {
          seen[j * n_t + i] = 1;
          stack.push_back(j * n_t + i);
        }
    while (!stack.empty()) {
      const int g = stack.back();
      stack.pop_back();
      const int i = g % n_t, j = g / n_t;
      const int nb[4][2] = {{i - 1, j}, {i + 1, j}, {i, j - 1}, {i, j + 1}};
      for (const auto& q : nb) {
        if (q[0] < 0 || q[0] >= n_t || q[1] < 0 || q[1] >= rows) continue;
        const int h = q[1] * n_t + q[0];
        if (mask[h] && !seen[h]) {
          seen[h] = 1;
          stack.push_back(h);
        }
      }
    }
    mask.swap(seen);
  };
  connected(keep);
  for (int j = 0; j < rows; ++j)
    for (int i = 0; i < n_t; ++i)
      if (keep[j * n_t + i]) accept({col_x(i), row_z(j), 1, 0, i, j, j >= p.free_rows});

  // top tendon: the bottom one turned about the centre (x, z) -> (-x, L - z)
  std::vector<std::uint8_t> top(keep.size(), 0);
  for (int j = 0; j < rows; ++j)
    for (int i = 0; i < n_t; ++i)
      if (keep[j * n_t + i]) top[j * n_t + i] = j < p.free_rows || hash.clear(-col_x(i), L - row_z(j), clearance);
  connected(top);
  for (int j = 0; j < rows; ++j)
    for (int i = 0; i < n_t; ++i)
      if (top[j * n_t + i]) accept({-col_x(i), L - row_z(j), 1, 1, i, j, j >= p.free_rows});

  // epimysium along the oblique faces: a chain one perpendicular spacing
  // outside the first and the last fiber, where it is clear
  const double starts[2] = {start.front() - p.min_pitch, start.back() + p.min_pitch};
  for (double z_start : starts)
    for (int i = 0; i < n_c; ++i) {
      const double x = x0 + i * s * p.sin_a, z = z_start + i * s * p.cos_a;
      if (z < p.z_lo - kTol * s || z > L - p.z_lo + kTol * s) continue;
      if (hash.clear(x, z, clearance)) accept({x, z, 2, -1, -1, i, true});
    }
  return pts;
}

inline std::uint64_t spread3(std::uint64_t v) {
  v &= 0x1fffffULL;
  v = (v | v << 32) & 0x1f00000000ffffULL;
  v = (v | v << 16) & 0x1f0000ff0000ffULL;
  v = (v | v << 8) & 0x100f00f00f00f00fULL;
  v = (v | v << 4) & 0x10c30c30c30c30c3ULL;
  v = (v | v << 2) & 0x1249249249249249ULL;
  return v;
}

}  // namespace detail

// Builds the whole model. Throws LayoutError (bad configuration) or
// std::logic_error (a construction that is not connected: a bug).
inline Layout make_layout(const Config& c) {
  using detail::sq;
  Layout out;
  out.plan = make_plan(c);
  const Plan& p = out.plan;
  const double s = p.spacing;
  const int n_y = p.layers, n_c = p.chain_elements;

  // the patterns (at most two distinct counts per layer)
  std::vector<std::vector<detail::PlanePoint>> pattern(n_y);
  for (int l = 0; l < n_y; ++l)
    pattern[l] = (l > 0 && p.per_layer[l] == p.per_layer[l - 1]) ? pattern[l - 1]
                                                                   : detail::layer_pattern(c, p, p.per_layer[l]);

  // elements, layer by layer, then the two epimysium sheets
  std::vector<std::int8_t> end_side;  // muscle: 0 bottom end, 1 top end
  auto add = [&](double x, double y, double z, Role role, int side, bool finger, int fiber, int end) {
    out.x.push_back(x);
    out.y.push_back(y);
    out.z.push_back(z);
    out.role.push_back(role);
    out.side.push_back(static_cast<std::int8_t>(side));
    out.finger.push_back(finger);
    out.fiber.push_back(fiber);
    end_side.push_back(static_cast<std::int8_t>(end));
    return static_cast<std::uint32_t>(out.x.size() - 1);
  };
  const long long n_fibers = c.fibers;
  out.fibers.assign(n_fibers, {});
  std::vector<std::uint32_t> finger_base;  // finger element next to the aponeurosis
  int fiber_offset = 0;
  // each element's place in the structured numbering: slab, group
  // (chains, tendon lattices, oblique epimysium, sheets), then layer, then
  // chain and index along it (lattice: row and column)
  std::vector<std::uint64_t> structured_key;
  // the slab of layer l (numbering_slabs <= 4: the key's top two bits)
  auto slab_of = [&](int l) {
    return static_cast<std::uint64_t>(static_cast<long long>(l) * c.numbering_slabs / n_y);
  };
  auto key = [&](int layer, std::uint64_t group, std::uint64_t a, std::uint64_t b, std::uint64_t d) {
    return slab_of(layer) << 62 | group << 60 | a << 40 | (b & 0xfffff) << 20 | (d & 0xfffff);
  };
  auto y_of = [&](int l) { return (l - 0.5 * (n_y - 1)) * s; };
  for (int l = 0; l < n_y; ++l) {
    const double y = y_of(l);
    for (const auto& q : pattern[l]) {
      const std::size_t before = out.x.size();
      if (q.kind == 0) {
        const int f = (q.chain + l) % 2 == 0 ? c.finger_length : 0;
        const int id = fiber_offset + q.chain;
        if (q.index < f || q.index >= n_c - f) {
          const int side = q.index < f ? 0 : 1;
          const auto e = add(q.x, y, q.z, kTendon, side, true, -1, -1);
          if (q.index == 0 || q.index == n_c - 1) finger_base.push_back(e);
        } else {
          const int end = q.index == f ? 0 : q.index == n_c - 1 - f ? 1 : -1;
          out.fibers[id].push_back(add(q.x, y, q.z, kMuscle, -1, false, id, end));
        }
      } else if (q.kind == 1) {
        const auto e = add(q.x, y, q.z, kTendon, q.side, false, -1, -1);
        if (q.index == 0) (q.side == 0 ? out.grip_bottom : out.grip_top).push_back(e);
      } else {
        add(q.x, y, q.z, kEpimysium, -1, false, -1, -1);
      }
      const auto L = static_cast<std::uint64_t>(l);
      if (q.kind == 0)
        structured_key.push_back(key(l, 0, L, q.chain, q.index));
      else if (q.kind == 1)  // side, layer, row (index), column (chain)
        structured_key.push_back(key(l, 1, static_cast<std::uint64_t>(q.side) << 16 | L, q.index, q.chain));
      else
        structured_key.push_back(key(l, 2, L, before >> 20, before));
    }
    fiber_offset += p.per_layer[l];
  }
  for (int sheet = 0; sheet < 2; ++sheet) {
    const int l = sheet == 0 ? 0 : n_y - 1;
    const double y = sheet == 0 ? y_of(0) - s : y_of(n_y - 1) + s;
    for (const auto& q : pattern[l])
      if (q.in_muscle) {
        structured_key.push_back(key(l, 3, static_cast<std::uint64_t>(sheet), out.x.size() >> 20, out.x.size()));
        add(q.x, y, q.z, kEpimysium, -1, false, -1, -1);
      }
  }
  if (structured_key.size() != out.size()) throw std::logic_error("pennate layout: a numbering key per element");

  // Morton numbering on cells of the spacing, for memory locality, or the
  // structured one (Config::structured_numbering)
  const std::size_t n = out.size();
  {
    std::vector<std::uint64_t> code = std::move(structured_key);
    if (!c.structured_numbering) {
      const double xmin = *std::min_element(out.x.begin(), out.x.end());
      const double ymin = *std::min_element(out.y.begin(), out.y.end());
      const double zmin = *std::min_element(out.z.begin(), out.z.end());
      auto cell = [&](double v, double v0) { return static_cast<std::uint64_t>(std::floor((v - v0) / s + 0.5)); };
      for (std::size_t e = 0; e < n; ++e)
        code[e] = detail::spread3(cell(out.x[e], xmin)) | detail::spread3(cell(out.y[e], ymin)) << 1 |
                  detail::spread3(cell(out.z[e], zmin)) << 2;
    }
    std::vector<std::uint32_t> order(n), rank(n);
    std::iota(order.begin(), order.end(), 0u);
    std::stable_sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) { return code[a] < code[b]; });
    for (std::uint32_t e = 0; e < n; ++e) rank[order[e]] = e;
    auto permute = [&](auto& v) {
      auto w = v;
      for (std::size_t e = 0; e < n; ++e) w[e] = v[order[e]];
      v.swap(w);
    };
    permute(out.x);
    permute(out.y);
    permute(out.z);
    permute(out.role);
    permute(out.side);
    permute(out.finger);
    permute(out.fiber);
    permute(end_side);
    for (auto& f : out.fibers)
      for (auto& e : f) e = rank[e];
    for (auto& e : out.grip_bottom) e = rank[e];
    for (auto& e : out.grip_top) e = rank[e];
    for (auto& e : finger_base) e = rank[e];
    std::sort(out.grip_bottom.begin(), out.grip_bottom.end());
    std::sort(out.grip_top.begin(), out.grip_top.end());
  }

  // bonds: one pass over the pairs closer than the longest cutoff
  const double tendon_cut = std::sqrt(2.0) * s * (1.0 + 1e-6);
  const double link_cut = c.link_cutoff * s * (1.0 + kTol);
  const double ecm_cut = c.ecm_cutoff * s * (1.0 + kTol);
  const double axial_cut = c.ecm_axial_cutoff * s * (1.0 + kTol);
  const double cos_axial = std::cos(c.ecm_axial_angle_deg * kPi / 180.0);
  const double dir[3] = {p.sin_a, 0.0, p.cos_a};  // every fiber's direction
  const double h = std::max({tendon_cut, link_cut, ecm_cut, axial_cut});
  std::vector<std::vector<std::uint64_t>> pairs(kFamilyCount);
  std::vector<std::uint8_t> anchored(n, 0);  // finger base bonded to the lattice
  std::vector<std::uint8_t> has_mtj(n, 0);   // fiber end with an mtj bond
  {
    const double x0 = *std::min_element(out.x.begin(), out.x.end());
    const double y0 = *std::min_element(out.y.begin(), out.y.end());
    const double z0 = *std::min_element(out.z.begin(), out.z.end());
    auto cx = [&](double v) { return static_cast<int>(std::floor((v - x0) / h)); };
    auto cy = [&](double v) { return static_cast<int>(std::floor((v - y0) / h)); };
    auto cz = [&](double v) { return static_cast<int>(std::floor((v - z0) / h)); };
    const int nx = cx(*std::max_element(out.x.begin(), out.x.end())) + 1;
    const int ny = cy(*std::max_element(out.y.begin(), out.y.end())) + 1;
    const int nz = cz(*std::max_element(out.z.begin(), out.z.end())) + 1;
    auto key = [&](int i, int j, int k) { return (static_cast<std::size_t>(k) * ny + j) * nx + i; };
    std::vector<std::uint32_t> offset(static_cast<std::size_t>(nx) * ny * nz + 1, 0), members(n);
    for (std::size_t e = 0; e < n; ++e) ++offset[key(cx(out.x[e]), cy(out.y[e]), cz(out.z[e])) + 1];
    std::partial_sum(offset.begin(), offset.end(), offset.begin());
    {
      std::vector<std::uint32_t> fill(offset.begin(), offset.end() - 1);
      for (std::uint32_t e = 0; e < n; ++e) members[fill[key(cx(out.x[e]), cy(out.y[e]), cz(out.z[e]))]++] = e;
    }
    for (std::uint32_t a = 0; a < n; ++a) {
      const int i0 = cx(out.x[a]), j0 = cy(out.y[a]), k0 = cz(out.z[a]);
      for (int k = std::max(k0 - 1, 0); k <= std::min(k0 + 1, nz - 1); ++k)
        for (int j = std::max(j0 - 1, 0); j <= std::min(j0 + 1, ny - 1); ++j)
          for (int i = std::max(i0 - 1, 0); i <= std::min(i0 + 1, nx - 1); ++i) {
            const std::size_t cell = key(i, j, k);
            for (std::uint32_t m = offset[cell]; m < offset[cell + 1]; ++m) {
              const std::uint32_t b = members[m];
              if (b <= a) continue;
              const double v[3] = {out.x[b] - out.x[a], out.y[b] - out.y[a], out.z[b] - out.z[a]};
              const double d = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
              if (d > h) continue;
              std::uint32_t u = a, w = b;  // u has the lower role
              if (out.role[u] > out.role[w]) std::swap(u, w);
              const std::uint64_t pair = static_cast<std::uint64_t>(a) << 32 | b;
              const int ru = out.role[u], rw = out.role[w];
              int family = -1;
              if (ru == kMuscle && rw == kMuscle) {
                if (out.fiber[u] == out.fiber[w]) continue;  // fiber bonds come from the chains
                const double along = std::fabs(v[0] * dir[0] + v[1] * dir[1] + v[2] * dir[2]);
                if (along >= cos_axial * d) {
                  if (d <= axial_cut) family = kEcmAxial;
                } else if (d <= ecm_cut) {
                  family = kEcm;
                }
              } else if (ru == kMuscle && rw == kTendon) {
                if (end_side[u] >= 0 && end_side[u] == out.side[w] && d <= link_cut) {
                  family = kMtj;
                  has_mtj[u] = 1;
                }
              } else if (ru == kTendon && rw == kTendon) {
                if (out.side[u] == out.side[w] && d <= tendon_cut) {
                  family = kTendonFamily;
                  if (out.finger[u] != out.finger[w]) anchored[out.finger[u] ? u : w] = 1;
                }
              } else if (ru == kTendon && rw == kEpimysium) {
                if (d <= link_cut) family = kTendonEpimysium;
              } else if (d <= link_cut) {  // muscle or epimysium with epimysium
                family = kEpimysiumFamily;
              }
              if (family >= 0) pairs[family].push_back(pair);
            }
          }
    }
  }
  // the nearest element of `side` (lattice only when `lattice`)
  auto nearest_tendon = [&](std::uint32_t e, int side, bool lattice) {
    std::uint32_t best = static_cast<std::uint32_t>(n);
    double best_d = 0.0;
    for (std::uint32_t t = 0; t < n; ++t) {
      if (t == e || out.role[t] != kTendon || out.side[t] != side || (lattice && out.finger[t])) continue;
      const double d = sq(out.x[t] - out.x[e]) + sq(out.y[t] - out.y[e]) + sq(out.z[t] - out.z[e]);
      if (best == n || d < best_d) {
        best = t;
        best_d = d;
      }
    }
    if (best == n) throw std::logic_error("no tendon element to anchor element " + std::to_string(e));
    return best;
  };
  auto pair_of = [](std::uint32_t a, std::uint32_t b) {
    return static_cast<std::uint64_t>(std::min(a, b)) << 32 | std::max(a, b);
  };
  for (std::uint32_t e : finger_base)
    if (!anchored[e]) pairs[kTendonFamily].push_back(pair_of(e, nearest_tendon(e, out.side[e], true)));
  for (const auto& f : out.fibers) {
    for (std::size_t k = 0; k + 1 < f.size(); ++k) pairs[kFiber].push_back(pair_of(f[k], f[k + 1]));
    if (!has_mtj[f.front()]) pairs[kMtj].push_back(pair_of(f.front(), nearest_tendon(f.front(), 0, false)));
    if (!has_mtj[f.back()]) pairs[kMtj].push_back(pair_of(f.back(), nearest_tendon(f.back(), 1, false)));
  }
  for (int fam = 0; fam < kFamilyCount; ++fam) {
    auto& v = pairs[fam];
    std::sort(v.begin(), v.end());
    v.erase(std::unique(v.begin(), v.end()), v.end());
    out.families[fam].first.reserve(v.size());
    out.families[fam].second.reserve(v.size());
    for (std::uint64_t q : v) {
      out.families[fam].first.push_back(static_cast<std::uint32_t>(q >> 32));
      out.families[fam].second.push_back(static_cast<std::uint32_t>(q & 0xffffffffu));
    }
  }

  // every element must hang together through the bonds
  {
    std::vector<std::uint32_t> parent(n);
    std::iota(parent.begin(), parent.end(), 0u);
    auto find = [&](std::uint32_t e) {
      while (parent[e] != e) e = parent[e] = parent[parent[e]];
      return e;
    };
    std::size_t components = n;
    for (const auto& fam : out.families)
      for (std::size_t b = 0; b < fam.size(); ++b) {
        const std::uint32_t u = find(fam.first[b]), w = find(fam.second[b]);
        if (u != w) {
          parent[u] = w;
          --components;
        }
      }
    if (components != 1) {
      std::uint32_t lonely = 0;
      for (std::uint32_t e = 0; e < n; ++e)
        if (find(e) != find(0)) lonely = e;
      static const char* roles[] = {"muscle", "tendon", "epimysium"};
      throw std::logic_error("the built model falls into " + std::to_string(components) +
                             " unconnected parts (e.g. the " + roles[out.role[lonely]] + " element at (" +
                             detail::mm(out.x[lonely]) + ", " + detail::mm(out.y[lonely]) + ", " +
                             detail::mm(out.z[lonely]) + "))");
    }
  }
  return out;
}

}  // namespace myodem::pennate
