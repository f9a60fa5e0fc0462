// The equivalent MTCs of BuildEquivalentMTC (paper Figure 4, architectures
// 2-4), as plain arrays: element positions and kinds, fiber chains, sets and
// the element pairs of each bond family. Header-only and free of the SDK, so
// the plugin (which turns it into spheres and bonds of a Model) and the tests
// build exactly the same thing. See README.md for the construction.
//
// Frame: z is the MTC axis; the fibers' direction is t = (sin a, 0, cos a)
// (a = fiber_angle), n = (cos a, 0, -sin a) is the in-plane normal to the
// fibers. The bottom tendon is z in [0, T], the muscle z in [T, T + L], the
// top tendon z in [T + L, 2T + L]. The muscle's centre is (0, 0, T + L/2).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>
#include <vector>

namespace myodem::mtc {

enum class Shape { kParallelepiped, kCylinder };

// What an element is; the plugin maps kinds to materials.
enum class Kind : std::uint8_t {
  kTendonBottom,  // bottom tendon (material tendon)
  kTendonTop,     // top tendon (material tendon)
  kFiber,         // muscle fiber (material muscle)
  kSheath,        // epimysium on the sides (material epimysium)
  kCap,           // epimysium closing the muscle's ends around the tendon
};

// How the fibers fill the shape at a non-zero angle (README.md):
// oblique = the shape is sheared along the fibers, every fiber of full length
// from tendon to tendon; upright = the shape stands along z and the fibers
// are the lines of a lattice tilted by the angle, clipped by the shape: most
// end on the epimysium of the sides.
enum class Construction { kOblique, kUpright };

struct Config {
  Shape shape = Shape::kParallelepiped;
  Construction construction = Construction::kOblique;
  double angle_deg = 0.0;         // fiber angle to z (deg), [0, 90)
  long long fibers = 400;
  double muscle_length = 0.134;   // m
  double tendon_length = 0.0134;  // m, each tendon
  double muscle_width = 0.0121;   // m (cylinder: diameter of equal area)
  double tendon_width = 0.0067;   // m (cylinder: diameter of equal area)
  double element_radius = 0.0;    // m, 0 = auto
  bool epimysium = true;
  double link_cutoff = 1.5;       // ecm / epimysium / tendon_epimysium, in fiber spacings
  double axial_cutoff = 2.3;      // ecm_axial, in fiber spacings
  double axial_angle_deg = 30.0;  // ecm_axial: bond within this angle of the fiber direction
};

// A parameter whose value cannot be built; `param` names it.
struct GeometryError : std::invalid_argument {
  GeometryError(std::string p, const std::string& message)
      : std::invalid_argument(message), param(std::move(p)) {}
  std::string param;
};

// One straight line of elements along t (or along z): a fiber, or a line of
// the sheath. Element m (0 <= m <= springs) is at anchor + (mu0 + m * h) * d,
// d = t, or z for a vertical line.
struct Line {
  double ax = 0, ay = 0, az = 0;  // anchor (m)
  double mu0 = 0;                 // parameter of the first element (m)
  double h = 0;                   // distance between consecutive elements (m)
  int springs = 0;                // elements - 1
  bool fiber = true;              // false: sheath
  bool vertical = false;          // along z instead of t (upright sheath)
  // a fiber's first / last element faces a tendon plane (gets a junction);
  // false where the fiber ends on the sides (upright construction)
  bool bottom_junction = true, top_junction = true;
};

// Names and order of the bond families.
inline constexpr std::array<const char*, 7> kFamilies = {
    "fiber", "tendon", "mtj", "ecm", "ecm_axial", "epimysium", "tendon_epimysium"};
enum FamilyId { kFiberFamily, kTendonFamily, kMtjFamily, kEcmFamily, kEcmAxialFamily,
                kEpimysiumFamily, kTendonEpimysiumFamily };

// Everything derived from the Config that does not need the elements: the
// checks of the parameters and the lines. Cheap (no element is placed).
struct Plan {
  Config config;
  double theta = 0, tx = 0, tz = 1;  // fiber direction t = (tx, 0, tz)
  double spacing = 0;          // fiber spacing: z-section (prism), perpendicular (cylinder) (m)
  double radius = 0;           // element radius (m)
  double z_mid = 0;            // T + L/2
  std::vector<Line> lines;     // the `fibers` fibers first, then the sheath
  std::size_t fiber_count = 0;
  // tendons: lattice points (p + offset, q + offset) * tendon_spacing around
  // the tendon's axis, layers (k + 1/2) * tendon_h
  std::vector<std::array<int, 2>> tendon_points;
  double tendon_offset = 0;    // 0 or 0.5
  double tendon_spacing = 0;   // lateral (m)
  double tendon_h = 0;         // between layers (m)
  int tendon_layers = 0;
  double bottom_x = 0, top_x = 0;  // x of the tendons' axes (m)
  double tendon_radius = 0;    // cylinder: radius of the tendon's disc (m)
  double bundle_radius = 0;    // cylinder: radius of the fiber bundle, perpendicular section (m)
  double sheath_radius = 0;    // cylinder: radius of the sheath's lines, perpendicular section (m)

  double element_estimate() const {
    double n = 2.0 * tendon_layers * tendon_points.size();
    for (const Line& l : lines) n += l.springs + 3;
    return n;
  }
};

// Counts realisable by the cylinder's disk grid (cell-centred square lattice
// points within a radius, whole distance shells), up to `limit`.
inline std::vector<long long> disk_counts(long long limit) {
  std::vector<long long> d2;  // (2p+1)^2 + (2q+1)^2 for points (p+1/2, q+1/2)
  const long long side = static_cast<long long>(std::sqrt(double(limit))) + 2;
  for (long long p = -side; p < side; ++p)
    for (long long q = -side; q < side; ++q) d2.push_back((2 * p + 1) * (2 * p + 1) + (2 * q + 1) * (2 * q + 1));
  std::sort(d2.begin(), d2.end());
  std::vector<long long> counts;
  const long long max_d2 = (2 * side - 1) * (2 * side - 1);  // complete up to here
  for (std::size_t i = 0; i < d2.size(); ++i) {
    if (d2[i] > max_d2) break;
    if (i + 1 == d2.size() || d2[i + 1] != d2[i]) {
      const long long c = static_cast<long long>(i + 1);
      if (c > limit) break;
      counts.push_back(c);
    }
  }
  return counts;
}

// The disk grid of exactly `count` points (cell-centred, in units of the
// spacing), sorted by distance then angle; empty if count is not realisable.
inline std::vector<std::array<double, 2>> disk_grid(long long count) {
  struct P { long long d2; double angle; double u, v; };
  std::vector<P> pts;
  const long long side = static_cast<long long>(std::sqrt(double(count))) + 2;
  for (long long p = -side; p < side; ++p)
    for (long long q = -side; q < side; ++q) {
      const double u = p + 0.5, v = q + 0.5;
      pts.push_back({(2 * p + 1) * (2 * p + 1) + (2 * q + 1) * (2 * q + 1), std::atan2(v, u), u, v});
    }
  std::sort(pts.begin(), pts.end(), [](const P& a, const P& b) {
    return a.d2 != b.d2 ? a.d2 < b.d2 : a.angle < b.angle;
  });
  std::vector<std::array<double, 2>> out;
  if (count < 1 || static_cast<std::size_t>(count) > pts.size()) return out;
  if (static_cast<std::size_t>(count) < pts.size() && pts[count].d2 == pts[count - 1].d2) return out;
  for (long long i = 0; i < count; ++i) out.push_back({pts[i].u, pts[i].v});
  return out;
}

namespace detail {

inline std::string num(double v) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.6g", v);
  return buffer;
}

inline std::string nearest_counts(const std::vector<long long>& valid, long long n) {
  long long below = -1, above = -1;
  for (long long c : valid) {
    if (c <= n) below = c;
    if (c >= n && above < 0) above = c;
  }
  std::string s;
  if (below > 0) s += std::to_string(below);
  if (above > 0 && above != below) s += (s.empty() ? "" : " or ") + std::to_string(above);
  return s.empty() ? "" : " (nearest: " + s + ")";
}

// springs and spacing of a segment of length `length` with elements of
// radius r: the most springs whose spacing is >= 2r
inline int springs_for(double length, double r) {
  return static_cast<int>(std::floor(length / (2.0 * r) * (1.0 + 1e-12)));
}

// the smallest distance between two elements of the sheared prism lattice:
// lines on a square grid of spacing s in z-sections, elements at h along t
inline double prism_min_distance(double s, double h, double sin_a, double cos_a) {
  double best = std::numeric_limits<double>::infinity();
  for (int a = -3; a <= 3; ++a)
    for (int b = 0; b <= 3; ++b)
      for (int d = -8; d <= 8; ++d) {
        if (a == 0 && b == 0 && d == 0) continue;
        const double x = a * s + d * h * sin_a, y = b * s, z = d * h * cos_a;
        best = std::min(best, std::sqrt(x * x + y * y + z * z));
      }
  return best;
}

// lines of the sheath on a circle of radius `radius`, at least `s` apart
inline int ring_count(double s, double radius) {
  return std::max(3, static_cast<int>(std::floor(M_PI / std::asin(std::min(1.0, s / (2 * radius))))));
}

// The upright construction's lines (README.md, "Upright"). Fibers: the lines
// of the lattice u = (i + o) s cos a along n, y = (j + o) s, elements 2r
// apart along t in phase on every line (mu = mu_0 + m 2r: a rectangular lattice
// tilted by a, so that every element has the same ECM neighbours), clipped
// to the muscle (centres within r of the tendon planes, x within the
// outermost fiber column of the z-section at that y); a line keeps at least
// two elements. The phase leaves a gap of up to 2r cos a between a fiber's
// end and the tendon plane, which its junction bonds span. Sheath: the
// lattice's lines one spacing outside in y (prism), and vertical lines one
// spacing outside the fibers' x extent (or radius, cylinder).
inline void plan_upright_lines(Plan& p, const std::vector<std::array<double, 2>>& grid, long long side) {
  const Config& c = p.config;
  const bool prism = c.shape == Shape::kParallelepiped;
  const double s = p.spacing, r = p.radius, L = c.muscle_length, T = c.tendon_length;
  const double sa = p.tx, ca = p.tz, h = 2 * r, su = s * ca;
  const double zlo = T + r - p.z_mid, zhi = T + L - r - p.z_mid;  // relative to mid-height
  const double eps = 1e-9 * s;
  // mu = phase + m h on every line: the central line starts on the bottom
  // tendon plane (at 0 deg, every line)
  const double phase = zlo / ca;
  // half extent of the fibers' x at y, and the fibers' largest radius
  double half_x = 0.5 * (c.muscle_width - s) + eps, rho = 0;
  for (const auto& g : grid) rho = std::max(rho, std::hypot(g[0], g[1]) * s);
  rho += eps;
  auto extent = [&](double y) {
    if (prism) return half_x;
    return std::fabs(y) <= rho ? std::sqrt(rho * rho - y * y) : -1.0;
  };
  // one line of the lattice at (u, y), clipped to |x| <= X; false if it keeps
  // fewer than two elements
  auto clip = [&](double u, double y, double X, bool fiber) {
    if (X < 0) return false;
    double lo = (zlo + u * sa) / ca, hi = (zhi + u * sa) / ca;
    bool bottom = true, top = true;
    if (sa > 0) {
      const double xlo = (-X - u * ca) / sa, xhi = (X - u * ca) / sa;
      if (xlo > lo) lo = xlo, bottom = false;
      if (xhi < hi) hi = xhi, top = false;
    } else if (std::fabs(u) > X) {
      return false;
    }
    const long long m0 = static_cast<long long>(std::ceil((lo - phase) / h - 1e-9));
    const long long m1 = static_cast<long long>(std::floor((hi - phase) / h + 1e-9));
    if (m1 - m0 < 1) return false;
    Line l;
    l.ax = u * ca;
    l.ay = y;
    l.az = p.z_mid - u * sa;
    l.mu0 = phase + double(m0) * h;
    l.h = h;
    l.springs = static_cast<int>(m1 - m0);
    l.fiber = fiber;
    l.bottom_junction = bottom;
    l.top_junction = top;
    p.lines.push_back(l);
    return true;
  };
  // prism: x = (i - (side - 1)/2) s in a z-section; cylinder: (i + 1/2) s
  const double o = prism ? -0.5 * double(side - 1) : 0.5;
  const double reach_x = (prism ? half_x : rho) * ca + 0.5 * L * sa;
  const long long imax = static_cast<long long>(std::ceil(reach_x / su)) + 2;
  const long long jlo = prism ? 0 : -static_cast<long long>(std::ceil(rho / s)) - 1;
  const long long jhi = prism ? side - 1 : -jlo;
  for (long long j = jlo; j <= jhi; ++j)
    for (long long i = -imax; i <= imax; ++i) {
      const double y = (double(j) + o) * s;
      clip((double(i) + o) * su, y, extent(y), true);
    }
  p.fiber_count = p.lines.size();
  if (!c.epimysium) return;
  const int nz = springs_for(L - 2 * r, r);
  auto vertical = [&](double x, double y) {
    Line l;
    l.ax = x;
    l.ay = y;
    l.az = p.z_mid;
    l.mu0 = -0.5 * (L - 2 * r);
    l.h = (L - 2 * r) / nz;
    l.springs = nz;
    l.fiber = false;
    l.vertical = true;
    p.lines.push_back(l);
  };
  if (prism) {
    for (long long j : {-1LL, side})
      for (long long i = -imax; i <= imax; ++i) clip((double(i) + o) * su, (double(j) + o) * s, half_x, false);
    for (long long j = -1; j <= side; ++j)
      for (double x : {-half_x - s, half_x + s}) vertical(x, (double(j) + o) * s);
  } else {
    const double rs = rho + s;
    p.sheath_radius = rs;
    const int count = ring_count(s, rs);
    for (int k = 0; k < count; ++k) vertical(rs * std::cos(2 * M_PI * k / count), rs * std::sin(2 * M_PI * k / count));
  }
}

}  // namespace detail

// Checks the configuration and lays out the lines and the tendon lattice.
// Throws GeometryError naming the parameter at fault.
inline Plan make_plan(const Config& c) {
  using detail::num;
  Plan p;
  p.config = c;
  const double L = c.muscle_length, T = c.tendon_length, W = c.muscle_width, Wt = c.tendon_width;
  if (!(L > 0)) throw GeometryError("muscle_length", "must be > 0, got " + num(L));
  if (!(T > 0)) throw GeometryError("tendon_length", "must be > 0, got " + num(T));
  if (!(W > 0)) throw GeometryError("muscle_width", "must be > 0, got " + num(W));
  if (!(Wt > 0)) throw GeometryError("tendon_width", "must be > 0, got " + num(Wt));
  if (Wt > W)
    throw GeometryError("tendon_width", "the tendon (" + num(Wt) + " m) is wider than the muscle (muscle_width " +
                                            num(W) + " m)");
  if (!(c.angle_deg >= 0.0 && c.angle_deg < 90.0))
    throw GeometryError("fiber_angle", "must be in [0, 90) degrees (at 90 no fiber joins the tendons), got " +
                                           num(c.angle_deg));
  if (!(c.element_radius >= 0)) throw GeometryError("element_radius", "must be >= 0, got " + num(c.element_radius));
  if (c.fibers < 1) throw GeometryError("fibers", "must be >= 1, got " + std::to_string(c.fibers));
  if (c.fibers > 1000000) throw GeometryError("fibers", "must be <= 1000000, got " + std::to_string(c.fibers));
  if (!(c.link_cutoff >= 1.25 && c.link_cutoff <= 4.0))
    throw GeometryError("link_cutoff", "must be in [1.25, 4] fiber spacings, got " + num(c.link_cutoff));
  if (!(c.axial_cutoff >= 1.0 && c.axial_cutoff <= 4.0))
    throw GeometryError("ecm_axial_cutoff", "must be in [1, 4] fiber spacings, got " + num(c.axial_cutoff));
  if (!(c.axial_angle_deg > 0.0 && c.axial_angle_deg < 90.0))
    throw GeometryError("ecm_axial_angle", "must be in (0, 90) degrees, got " + num(c.axial_angle_deg));

  p.theta = c.angle_deg * M_PI / 180.0;
  const double sa = std::sin(p.theta), ca = std::cos(p.theta);
  p.tx = sa;
  p.tz = ca;
  p.z_mid = T + 0.5 * L;
  const bool prism = c.shape == Shape::kParallelepiped;
  const bool upright = c.construction == Construction::kUpright;
  // oblique: the tendons sit under the muscle's ends, L tan a apart along x;
  // upright: both on the z axis
  p.bottom_x = upright ? 0.0 : -0.5 * L * std::tan(p.theta);
  p.top_x = -p.bottom_x;

  // -- fiber cross-section and radius
  std::vector<std::array<double, 2>> grid;  // fiber positions in units of the spacing
  long long side = 0;
  if (prism) {
    side = static_cast<long long>(std::llround(std::sqrt(double(c.fibers))));
    if (side * side != c.fibers) {
      std::vector<long long> squares;
      for (long long k = 1; k * k <= 4 * c.fibers + 4; ++k) squares.push_back(k * k);
      throw GeometryError("fibers", "the parallelepiped's fibers are a square grid: " + std::to_string(c.fibers) +
                                        " is not a perfect square" + detail::nearest_counts(squares, c.fibers));
    }
    p.spacing = W / double(side);  // in z-sections
  } else {
    grid = disk_grid(c.fibers);
    if (grid.empty())
      throw GeometryError("fibers", "the cylinder's fibers are a disk grid (whole shells of a square lattice): " +
                                        std::to_string(c.fibers) + " is not realisable" +
                                        detail::nearest_counts(disk_counts(2 * c.fibers + 16), c.fibers));
    // oblique: the grid is in the perpendicular section, of area W^2 cos(a)
    // so that the z-section has area W^2; upright: in the z-section (a disc
    // of area W^2), the fibers that cross the muscle's mid-height
    const double section = upright ? 1.0 : ca;
    p.spacing = W * std::sqrt(section / double(c.fibers));
    p.bundle_radius = W * std::sqrt(section / M_PI);
  }
  const double s = p.spacing;
  auto prism_h = [&](double r) {
    const double length = (L - 2 * r) / ca;
    const int n = detail::springs_for(length, r);
    return n >= 1 ? length / n : 2 * r;
  };
  if (upright) {
    // the tilted lattice: lines s cos(a) apart along n (so s apart along x
    // in a z-section) and s along y, elements 2r apart along the lines
    const double limit = s * ca;
    p.radius = c.element_radius > 0 ? c.element_radius : 0.5 * limit;
    if (2 * p.radius > limit * (1 + 1e-12))
      throw GeometryError("element_radius",
                          "elements of radius " + num(p.radius) + " m overlap: the tilted fiber lattice puts lines " +
                              num(limit) + " m apart (fiber spacing " + num(s) + " m x cos(fiber_angle)); use at most " +
                              num(0.5 * limit) + " m");
  } else if (c.element_radius > 0) {
    p.radius = c.element_radius;
    const double limit = prism ? detail::prism_min_distance(s, prism_h(p.radius), sa, ca) : s;
    if (2 * p.radius > limit * (1 + 1e-12))
      throw GeometryError("element_radius",
                          "elements of radius " + num(p.radius) + " m overlap: the fiber lattice puts centres " +
                              num(limit) + " m apart (fiber spacing " + num(s) + " m); use at most " +
                              num(0.5 * limit) + " m");
  } else {
    p.radius = 0.5 * s;
    // sheared prism at a > 30 deg: staggered neighbours come closer than s,
    // take half the perpendicular spacing instead
    if (prism && detail::prism_min_distance(s, prism_h(p.radius), sa, ca) < 2 * p.radius * (1 - 1e-12))
      p.radius = 0.5 * s * ca;
  }
  const double r = p.radius;

  // -- tendons
  const int mt = detail::springs_for(Wt, r);
  if (mt < 1)
    throw GeometryError("element_radius", "elements of radius " + num(r) + " m do not fit the tendon (tendon_width " +
                                              num(Wt) + " m)");
  p.tendon_layers = detail::springs_for(T, r);
  if (p.tendon_layers < 1)
    throw GeometryError("tendon_length", "must be >= one element diameter (" + num(2 * r) + " m), got " + num(T));
  // size check before anything is allocated: fibers of length L / cos(a),
  // so a large angle alone can make the model huge
  {
    auto count = [&](double radius, double cos_a) {
      const double side_t = std::floor(Wt / (2 * radius)), layers = std::floor(T / (2 * radius));
      return double(c.fibers) * (L / cos_a / (2 * radius) + 1) + 2.0 * layers * side_t * side_t;
    };
    const double estimate = count(r, upright ? 1.0 : ca);
    // the same model at angle 0 (and its auto radius): is the angle to blame?
    const double straight = count(c.element_radius > 0 ? r : 0.5 * W / std::sqrt(double(c.fibers)), 1.0);
    if (estimate > 3e7)
      throw GeometryError(straight <= 3e7 ? "fiber_angle" : "element_radius",
                          "the model would have about " + num(estimate) +
                              " elements (limit 3e7): use a smaller fiber_angle, fewer fibers or larger elements");
  }
  p.tendon_h = T / p.tendon_layers;
  p.tendon_spacing = Wt / mt;
  p.tendon_offset = mt % 2 == 0 ? 0.5 : 0.0;
  const int lo = mt % 2 == 0 ? -mt / 2 : -(mt - 1) / 2;
  const int hi = lo + mt - 1;
  p.tendon_radius = Wt / std::sqrt(M_PI);
  const double rt = p.tendon_radius / p.tendon_spacing;
  const int reach = static_cast<int>(std::ceil(rt)) + 1;
  for (int q = prism ? lo : -reach; q <= (prism ? hi : reach); ++q)
    for (int pp = prism ? lo : -reach; pp <= (prism ? hi : reach); ++pp) {
      const double u = pp + p.tendon_offset, v = q + p.tendon_offset;
      if (prism || u * u + v * v <= rt * rt * (1 + 1e-12)) p.tendon_points.push_back({pp, q});
    }

  // -- lines
  if (upright) {
    detail::plan_upright_lines(p, grid, side);
  } else if (prism) {
    const double length = (L - 2 * r) / ca;
    const int n = detail::springs_for(length, r);
    if (n < 1)
      throw GeometryError("muscle_length", "the fibers are shorter than one element diameter (" + num(2 * r) + " m)");
    const double h = length / n;
    const double mu0 = -0.5 * length;
    auto add = [&](long long i, long long j, bool fiber) {
      Line l;
      l.ax = (double(i) - 0.5 * double(side - 1)) * s;
      l.ay = (double(j) - 0.5 * double(side - 1)) * s;
      l.az = p.z_mid;
      l.mu0 = mu0;
      l.h = h;
      l.springs = n;
      l.fiber = fiber;
      p.lines.push_back(l);
    };
    for (long long j = 0; j < side; ++j)
      for (long long i = 0; i < side; ++i) add(i, j, true);
    p.fiber_count = p.lines.size();
    if (c.epimysium)
      for (long long j = -1; j <= side; ++j)
        for (long long i = -1; i <= side; ++i)
          if (i == -1 || j == -1 || i == side || j == side) add(i, j, false);
  } else {
    const double Lp = L / ca;  // length of the cylinder along its axis
    auto add = [&](double u, double v, bool fiber, std::size_t k) {
      Line l;
      l.ax = u * ca;
      l.ay = v;
      l.az = p.z_mid - u * sa;
      const double lo_mu = std::max(-0.5 * Lp + r, (-0.5 * L + r + u * sa) / ca);
      const double hi_mu = std::min(0.5 * Lp - r, (0.5 * L - r + u * sa) / ca);
      const double length = hi_mu - lo_mu;
      const int n = length > 0 ? detail::springs_for(length, r) : 0;
      if (n < 1) {
        if (!fiber) return;  // a sheath line that does not fit: left out
        throw GeometryError("fiber_angle", "at " + num(c.angle_deg) + " degrees fiber " + std::to_string(k) +
                                               " is shorter than one element diameter");
      }
      l.mu0 = lo_mu;
      l.h = length / n;
      l.springs = n;
      l.fiber = fiber;
      p.lines.push_back(l);
    };
    double rho_max = 0;
    for (std::size_t k = 0; k < grid.size(); ++k) {
      add(grid[k][0] * s, grid[k][1] * s, true, k);
      rho_max = std::max(rho_max, std::hypot(grid[k][0], grid[k][1]) * s);
    }
    p.fiber_count = p.lines.size();
    if (c.epimysium) {
      const double rho = rho_max + s;
      p.sheath_radius = rho;
      const int count = detail::ring_count(s, rho);
      for (int k = 0; k < count; ++k) {
        const double phi = 2 * M_PI * k / count;
        add(rho * std::cos(phi), rho * std::sin(phi), false, 0);
      }
    }
  }
  if (p.element_estimate() > 3e7)
    throw GeometryError("element_radius", "the model would have about " + num(p.element_estimate()) +
                                              " elements (limit 3e7): use fewer fibers or larger elements");
  return p;
}

struct Family {
  std::vector<std::uint32_t> first, second;  // first < second, sorted
  std::size_t size() const { return first.size(); }
};

struct Layout {
  std::vector<double> x, y, z;
  std::vector<Kind> kind;
  std::vector<std::int32_t> line;  // index in Plan::lines, -1 for tendon and cap
  std::vector<std::vector<std::uint32_t>> fibers;  // bottom to top
  std::vector<std::uint32_t> tendon_bottom, tendon_top, tendon, fiber_elements, epimysium, mtj;
  std::array<Family, kFamilies.size()> families;

  std::size_t size() const { return x.size(); }
  std::size_t bond_count() const {
    std::size_t n = 0;
    for (const auto& f : families) n += f.size();
    return n;
  }
};

// Places every element and builds every bond of the plan.
inline Layout make_layout(const Plan& p) {
  const Config& c = p.config;
  const bool prism = c.shape == Shape::kParallelepiped;
  const double s = p.spacing, L = c.muscle_length, T = c.tendon_length;
  Layout out;
  auto add = [&](double x, double y, double z, Kind kind, std::int32_t line) {
    out.x.push_back(x);
    out.y.push_back(y);
    out.z.push_back(z);
    out.kind.push_back(kind);
    out.line.push_back(line);
    return static_cast<std::uint32_t>(out.x.size() - 1);
  };
  auto bond = [&](FamilyId f, std::uint32_t a, std::uint32_t b) {
    out.families[f].first.push_back(std::min(a, b));
    out.families[f].second.push_back(std::max(a, b));
  };

  // -- tendons: layer-major, `ids[k][point]`
  const std::size_t np = p.tendon_points.size();
  auto build_tendon = [&](double x_axis, double z0, Kind kind) {
    std::vector<std::vector<std::uint32_t>> ids(p.tendon_layers, std::vector<std::uint32_t>(np));
    for (int k = 0; k < p.tendon_layers; ++k)
      for (std::size_t q = 0; q < np; ++q) {
        const double u = (p.tendon_points[q][0] + p.tendon_offset) * p.tendon_spacing;
        const double v = (p.tendon_points[q][1] + p.tendon_offset) * p.tendon_spacing;
        ids[k][q] = add(x_axis + u, v, z0 + (k + 0.5) * p.tendon_h, kind, -1);
        out.tendon.push_back(ids[k][q]);
      }
    return ids;
  };
  const auto bottom = build_tendon(p.bottom_x, 0.0, Kind::kTendonBottom);

  // -- fibers and sheath lines
  std::vector<std::vector<std::uint32_t>> line_ids(p.lines.size());
  std::vector<const Line*> fiber_lines;  // the line of out.fibers[k]
  for (std::size_t l = 0; l < p.lines.size(); ++l) {
    const Line& line = p.lines[l];
    const double dx = line.vertical ? 0.0 : p.tx, dz = line.vertical ? 1.0 : p.tz;
    for (int m = 0; m <= line.springs; ++m) {
      const double mu = line.mu0 + m * line.h;
      const std::uint32_t id = add(line.ax + mu * dx, line.ay, line.az + mu * dz,
                                   line.fiber ? Kind::kFiber : Kind::kSheath, static_cast<std::int32_t>(l));
      line_ids[l].push_back(id);
      (line.fiber ? out.fiber_elements : out.epimysium).push_back(id);
    }
    if (line.fiber) {
      out.fibers.push_back(line_ids[l]);
      fiber_lines.push_back(&line);
    }
  }

  const auto top = build_tendon(p.top_x, T + L, Kind::kTendonTop);

  // -- caps: the tendon's end layer continued, in material epimysium, over
  // the rest of the muscle's end (up to the sheath)
  if (c.epimysium) {
    std::vector<std::array<int, 2>> tendon_sorted = p.tendon_points;
    std::sort(tendon_sorted.begin(), tendon_sorted.end());
    const double st = p.tendon_spacing;
    const bool upright = c.construction == Construction::kUpright;
    const double half = prism ? 0.5 * c.muscle_width + 0.5 * s
                              : p.sheath_radius / (upright ? 1.0 : std::cos(p.theta));
    const double half_y = prism ? half : p.sheath_radius;
    const int reach = static_cast<int>(std::ceil(std::max(half, half_y) / st)) + 1;
    auto cap_layer = [&](double x_axis, double z) {
      for (int q = -reach; q <= reach; ++q)
        for (int pp = -reach; pp <= reach; ++pp) {
          if (std::binary_search(tendon_sorted.begin(), tendon_sorted.end(), std::array<int, 2>{pp, q})) continue;
          const double u = (pp + p.tendon_offset) * st, v = (q + p.tendon_offset) * st;
          const bool inside = prism ? std::fabs(u) <= half * (1 + 1e-12) && std::fabs(v) <= half_y * (1 + 1e-12)
                                    : (u / half) * (u / half) + (v / half_y) * (v / half_y) <= 1 + 1e-12;
          if (inside) out.epimysium.push_back(add(x_axis + u, v, z, Kind::kCap, -1));
        }
    };
    cap_layer(p.bottom_x, (p.tendon_layers - 0.5) * p.tendon_h);
    cap_layer(p.top_x, T + L + 0.5 * p.tendon_h);
  }
  for (std::uint32_t id : bottom.front()) out.tendon_bottom.push_back(id);
  for (std::uint32_t id : top.back()) out.tendon_top.push_back(id);

  // -- fiber springs: consecutive elements of a fiber
  for (const auto& f : out.fibers)
    for (std::size_t m = 0; m + 1 < f.size(); ++m) bond(kFiberFamily, f[m], f[m + 1]);

  // -- tendon lattice: face and edge neighbours (as BuildLattice)
  {
    int pmin = 0, pmax = 0;
    for (const auto& pt : p.tendon_points) {
      pmin = std::min({pmin, pt[0], pt[1]});
      pmax = std::max({pmax, pt[0], pt[1]});
    }
    const int width = pmax - pmin + 1;
    std::vector<std::int64_t> at(static_cast<std::size_t>(width) * width, -1);
    for (std::size_t q = 0; q < np; ++q)
      at[(p.tendon_points[q][1] - pmin) * width + (p.tendon_points[q][0] - pmin)] = static_cast<std::int64_t>(q);
    static constexpr int kOffsets[9][3] = {{1, 0, 0},  {-1, 1, 0}, {0, 1, 0}, {1, 1, 0}, {0, -1, 1},
                                           {-1, 0, 1}, {0, 0, 1},  {1, 0, 1}, {0, 1, 1}};
    for (const auto* ids : {&bottom, &top})
      for (int k = 0; k < p.tendon_layers; ++k)
        for (std::size_t q = 0; q < np; ++q)
          for (const auto& o : kOffsets) {
            const int pp = p.tendon_points[q][0] + o[0], qq = p.tendon_points[q][1] + o[1], kk = k + o[2];
            if (kk >= p.tendon_layers || pp < pmin || pp > pmax || qq < pmin || qq > pmax) continue;
            const std::int64_t other = at[(qq - pmin) * width + (pp - pmin)];
            if (other < 0) continue;
            bond(kTendonFamily, (*ids)[k][q], (*ids)[kk][other]);
          }
  }

  // -- myotendinous junction: each fiber end to the elements of the tendon's
  // layer facing the muscle within (nearest distance + tendon spacing / 2)
  auto junction = [&](std::uint32_t end, const std::vector<std::uint32_t>& layer) {
    double best = std::numeric_limits<double>::infinity();
    std::vector<double> d2(layer.size());
    for (std::size_t q = 0; q < layer.size(); ++q) {
      const double dx = out.x[layer[q]] - out.x[end], dy = out.y[layer[q]] - out.y[end],
                   dz = out.z[layer[q]] - out.z[end];
      d2[q] = dx * dx + dy * dy + dz * dz;
      best = std::min(best, d2[q]);
    }
    const double cut = std::sqrt(best) + 0.5 * p.tendon_spacing;
    for (std::size_t q = 0; q < layer.size(); ++q)
      if (d2[q] <= cut * cut) bond(kMtjFamily, end, layer[q]);
    out.mtj.push_back(end);
  };
  for (std::size_t k = 0; k < out.fibers.size(); ++k) {
    if (fiber_lines[k]->bottom_junction) junction(out.fibers[k].front(), bottom.back());
    if (fiber_lines[k]->top_junction) junction(out.fibers[k].back(), top.front());
  }
  std::sort(out.mtj.begin(), out.mtj.end());

  // -- neighbour links (cell grid): ecm, ecm_axial, epimysium, tendon_epimysium
  {
    const double link = c.link_cutoff * s, axial = c.axial_cutoff * s;
    const double cell = std::max(link, axial);
    const double cos_axial = std::cos(c.axial_angle_deg * M_PI / 180.0);
    const std::size_t n = out.size();
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    const std::vector<double>* pos[3] = {&out.x, &out.y, &out.z};
    for (std::size_t i = 0; i < n; ++i)
      for (int a = 0; a < 3; ++a) {
        lo[a] = std::min(lo[a], (*pos[a])[i]);
        hi[a] = std::max(hi[a], (*pos[a])[i]);
      }
    long long dim[3];
    for (int a = 0; a < 3; ++a) dim[a] = static_cast<long long>(std::floor((hi[a] - lo[a]) / cell)) + 1;
    auto cell_of = [&](std::size_t i, int a) {
      return std::min(dim[a] - 1, static_cast<long long>(std::floor(((*pos[a])[i] - lo[a]) / cell)));
    };
    const std::size_t cells = static_cast<std::size_t>(dim[0] * dim[1] * dim[2]);
    std::vector<std::uint32_t> start(cells + 1, 0), order(n);
    std::vector<std::size_t> cell_id(n);
    for (std::size_t i = 0; i < n; ++i) {
      cell_id[i] = static_cast<std::size_t>((cell_of(i, 2) * dim[1] + cell_of(i, 1)) * dim[0] + cell_of(i, 0));
      ++start[cell_id[i] + 1];
    }
    for (std::size_t k = 0; k < cells; ++k) start[k + 1] += start[k];
    {
      std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
      for (std::size_t i = 0; i < n; ++i) order[fill[cell_id[i]]++] = static_cast<std::uint32_t>(i);
    }
    auto is_tendon = [](Kind k) { return k == Kind::kTendonBottom || k == Kind::kTendonTop; };
    auto is_epi = [](Kind k) { return k == Kind::kSheath || k == Kind::kCap; };
    for (std::size_t i = 0; i < n; ++i) {
      const long long cx = cell_of(i, 0), cy = cell_of(i, 1), cz = cell_of(i, 2);
      const Kind ki = out.kind[i];
      for (long long dz = -1; dz <= 1; ++dz)
        for (long long dy = -1; dy <= 1; ++dy)
          for (long long dx = -1; dx <= 1; ++dx) {
            const long long x = cx + dx, y = cy + dy, z = cz + dz;
            if (x < 0 || y < 0 || z < 0 || x >= dim[0] || y >= dim[1] || z >= dim[2]) continue;
            const std::size_t cid = static_cast<std::size_t>((z * dim[1] + y) * dim[0] + x);
            for (std::uint32_t k = start[cid]; k < start[cid + 1]; ++k) {
              const std::uint32_t j = order[k];
              if (j <= i) continue;
              const Kind kj = out.kind[j];
              const bool ti = is_tendon(ki), tj = is_tendon(kj);
              if (ti && tj) continue;  // tendon lattice
              const double ex = out.x[j] - out.x[i], ey = out.y[j] - out.y[i], ez = out.z[j] - out.z[i];
              const double d2 = ex * ex + ey * ey + ez * ez;
              if (d2 > cell * cell) continue;
              const std::uint32_t a = static_cast<std::uint32_t>(i);
              if (ki == Kind::kFiber && kj == Kind::kFiber) {
                if (out.line[i] == out.line[j]) continue;  // fiber springs
                const double along = std::fabs(ex * p.tx + ez * p.tz);
                if (along > cos_axial * std::sqrt(d2)) {
                  if (d2 <= axial * axial) bond(kEcmAxialFamily, a, j);
                } else if (d2 <= link * link) {
                  bond(kEcmFamily, a, j);
                }
              } else if (ti || tj) {
                if ((is_epi(ki) || is_epi(kj)) && d2 <= link * link) bond(kTendonEpimysiumFamily, a, j);
                // tendon-fiber: the junction only
              } else if (d2 <= link * link) {
                bond(kEpimysiumFamily, a, j);  // epimysium with epimysium or fiber
              }
            }
          }
    }
  }

  for (auto& f : out.families) {
    std::vector<std::uint64_t> key(f.size());
    for (std::size_t b = 0; b < f.size(); ++b) key[b] = std::uint64_t(f.first[b]) << 32 | f.second[b];
    std::sort(key.begin(), key.end());
    key.erase(std::unique(key.begin(), key.end()), key.end());
    f.first.resize(key.size());
    f.second.resize(key.size());
    for (std::size_t b = 0; b < key.size(); ++b) {
      f.first[b] = static_cast<std::uint32_t>(key[b] >> 32);
      f.second[b] = static_cast<std::uint32_t>(key[b] & 0xffffffffu);
    }
  }
  std::sort(out.epimysium.begin(), out.epimysium.end());
  return out;
}

}  // namespace myodem::mtc
