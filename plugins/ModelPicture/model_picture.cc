// ModelPicture: a PNG picture of the model (elements coloured by material,
// optionally the bonds), drawn by gnuplot from a data file and a script
// written beside the PNG. Drawn when the plugin starts (the model is built
// by then) and/or at the end of its last Step.
#include <sys/wait.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "myodem/plugin.h"

namespace {

namespace fs = std::filesystem;
using myodem::Context;
using myodem::Model;
using myodem::Params;

constexpr double kPi = 3.14159265358979323846;

struct ModelPictureConfig {
  fs::path file = "model.png";  // relative to the run folder
  bool at_start = true;
  bool at_end = false;
  std::string title;            // "" = automatic
  double view_rot_x = 75.0;     // deg, gnuplot `set view rot_x, rot_z`
  double view_rot_z = 30.0;     // deg
  long long width = 800;        // px
  long long height = 1000;      // px
  bool bonds = false;
  double sphere_scale = 0.0;    // drawn radius / radius; 0 = 1, or 0.35 with bonds
  std::vector<std::string> hide;  // materials not drawn
  std::vector<std::string> bond_families;  // families whose bonds are drawn; empty: all
  std::vector<std::string> highlight;  // sets drawn in their own colours (the first set holding an element wins)
};

// a gnuplot double-quoted string
std::string quote(const std::string& text) {
  std::string out = "\"";
  for (char c : text) {
    if (c == '"' || c == '\\') out += '\\';
    if (c == '\n') {
      out += "\\n";
      continue;
    }
    out += c;
  }
  return out + "\"";
}

// a shell single-quoted word
std::string shell_quote(const std::string& text) {
  std::string out = "'";
  for (char c : text) {
    if (c == '\'') out += "'\\''";
    else out += c;
  }
  return out + "'";
}

std::string format(const char* fmt, double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, fmt, value);
  return buffer;
}

// colours of materials 0, 1, 2, ... (then again)
constexpr unsigned kColours[] = {0xc0392b, 0x2e86c1, 0x27ae60, 0xf39c12, 0x8e44ad,
                                 0x16a085, 0xd35400, 0x7f8c8d, 0xe84393, 0x2c3e50};
constexpr std::size_t kColourCount = sizeof kColours / sizeof *kColours;
// colours of the highlighted sets 0, 1, ... (then again): none of the
// first materials' (red muscle, blue tendon)
constexpr unsigned kHighlightColours[] = {0xf1c40f, 0x27ae60, 0x8e44ad, 0xe67e22, 0x1abc9c, 0x34495e};
constexpr std::size_t kHighlightCount = sizeof kHighlightColours / sizeof *kHighlightColours;

struct FileCloser {
  void operator()(std::FILE* f) const {
    if (f) std::fclose(f);
  }
};
using File = std::unique_ptr<std::FILE, FileCloser>;

File create_new(const fs::path& path) {
  File f(std::fopen(path.c_str(), "wx"));
  if (!f)
    throw myodem::Error("cannot create '" + path.string() + "': " +
                        (errno == EEXIST ? std::string("it already exists (output is never overwritten)")
                                         : std::string(std::strerror(errno))));
  return f;
}

void close_checked(File& f, const fs::path& path) {
  const bool ok = std::fflush(f.get()) == 0 && !std::ferror(f.get());
  const int e = errno;
  if (std::fclose(f.release()) != 0 || !ok)
    throw myodem::Error("writing '" + path.string() + "' failed: " + std::strerror(e));
}

// "a, b, c"
std::string join(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& name : names) out += (out.empty() ? "" : ", ") + name;
  return out;
}

// comma-separated names, trimmed, empty ones dropped
std::vector<std::string> split_names(const std::string& text) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (start <= text.size()) {
    std::size_t end = text.find(',', start);
    if (end == std::string::npos) end = text.size();
    std::string name = text.substr(start, end - start);
    const auto first = name.find_first_not_of(" \t\n");
    const auto last = name.find_last_not_of(" \t\n");
    if (first != std::string::npos) out.push_back(name.substr(first, last - first + 1));
    start = end + 1;
  }
  return out;
}

// the smallest of 1, 2, 5 times a power of ten that is >= raw
double nice_step(double raw) {
  const double decade = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * decade >= raw * (1 - 1e-9)) return m * decade;
  return 10.0 * decade;
}

class ModelPicture final : public myodem::Plugin {
 public:
  explicit ModelPicture(const Params& p) {
    const std::string& file = p.text("file");
    config_.file = fs::path(p.run_relative_path("file"));
    if (config_.file.extension() != ".png")
      throw myodem::ParamError("file", "must end with .png (the picture is a PNG), got '" + file + "'");
    const std::string& when = p.text("when");
    config_.at_start = when == "start" || when == "both";
    config_.at_end = when == "end" || when == "both";
    config_.title = p.text("title");
    config_.view_rot_x = p.in_range("view_rot_x", 0.0, 360.0);
    config_.view_rot_z = p.in_range("view_rot_z", 0.0, 360.0);
    config_.width = p.integer("width");
    if (config_.width < 100 || config_.width > 10000)
      throw myodem::ParamError("width", "must be in [100, 10000] pixels, got " + std::to_string(config_.width));
    config_.height = p.integer("height");
    if (config_.height < 100 || config_.height > 10000)
      throw myodem::ParamError("height", "must be in [100, 10000] pixels, got " + std::to_string(config_.height));
    config_.bonds = p.flag("bonds");
    config_.sphere_scale = p.non_negative("sphere_scale");
    config_.hide = split_names(p.text("hide"));
    config_.bond_families = split_names(p.text("bond_families"));
    config_.highlight = split_names(p.text("highlight"));
  }

  void declare(myodem::Declarations& d) const override {
    for (const char* extension : {".png", ".gp", ".dat"})
      d.writes(with_extension(config_.file, extension).string());
  }

  void init(Context& ctx) override {
    // check everything before the run: the pictures' files are new, gnuplot
    // is there
    for (const fs::path& png : pictures(ctx))
      for (const fs::path& f : {png, with_extension(png, ".gp"), with_extension(png, ".dat")})
        if (fs::exists(f))
          throw myodem::Error("'" + f.string() + "' already exists (output is never overwritten)");
    if (std::system("command -v gnuplot >/dev/null 2>&1") != 0)
      throw myodem::Error(
          "gnuplot not found (install the Debian package gnuplot-nox); "
          "it draws " + (ctx.run_dir / config_.file).string());
    if (ctx.model.element_count() == 0)
      throw myodem::Error("the model has no elements to draw");
    // the hidden materials, by id
    std::vector<std::string> names;
    for (const auto& m : ctx.model.materials()) names.push_back(m.name);
    hidden_.assign(names.size(), false);
    for (const std::string& name : config_.hide)
      hidden_[index_of("hide", "material", "materials", name, names)] = true;
    const std::vector<std::string> families = ctx.model.bond_family_names();
    for (const std::string& name : config_.bond_families) index_of("bond_families", "bond family", "families", name, families);
    const std::vector<std::string> sets = ctx.model.set_names();
    for (const std::string& name : config_.highlight) index_of("highlight", "set", "sets", name, sets);
    if (config_.at_start) draw(ctx, pictures(ctx).front(), "start");
  }

  // the position of `name` in `names`, or an error naming the attribute,
  // with a suggestion and the names there are
  static std::size_t index_of(const std::string& attribute, const std::string& what, const std::string& whats,
                              const std::string& name, const std::vector<std::string>& names) {
    const auto it = std::find(names.begin(), names.end(), name);
    if (it == names.end())
      throw myodem::Error("attribute '" + attribute + "': no " + what + " '" + name + "'" +
                          myodem::did_you_mean(name, names) + "; the " + whats + " are " + join(names));
    return static_cast<std::size_t>(it - names.begin());
  }

  bool drawn_family(const std::string& name) const {
    return config_.bond_families.empty() ||
           std::find(config_.bond_families.begin(), config_.bond_families.end(), name) != config_.bond_families.end();
  }

  void finish(Context& ctx) override {
    if (config_.at_end && !drawn_end_) {
      drawn_end_ = true;
      draw(ctx, pictures(ctx).back(), "end");
    }
  }

 private:
  static fs::path with_extension(fs::path path, const char* extension) {
    path.replace_extension(extension);
    return path;
  }

  // the PNG(s): `file`, or <stem>_start.png and <stem>_end.png for "both"
  std::vector<fs::path> pictures(const Context& ctx) const {
    const fs::path png = ctx.run_dir / config_.file;
    if (!(config_.at_start && config_.at_end)) return {png};
    const std::string stem = png.stem().string();
    return {png.parent_path() / (stem + "_start.png"), png.parent_path() / (stem + "_end.png")};
  }

  void draw(const Context& ctx, const fs::path& png, const char* moment) {
    const Model& model = ctx.model;
    const myodem::State& s = model.state();
    const std::size_t n = s.size();
    if (png.has_parent_path()) {
      std::error_code ec;
      fs::create_directories(png.parent_path(), ec);
      if (ec)
        throw myodem::Error("cannot create folder '" + png.parent_path().string() +
                            "': " + ec.message());
    }
    const fs::path data = with_extension(png, ".dat");
    const fs::path script = with_extension(png, ".gp");

    // the elements drawn: those of the materials not hidden
    const auto& materials = model.materials();
    std::vector<std::size_t> shown;
    shown.reserve(n);
    for (std::size_t i = 0; i < n; ++i)
      if (!is_hidden(s.material[i])) shown.push_back(i);
    if (shown.empty())
      throw myodem::Error("every element is of a hidden material, nothing to draw");
    // the highlighted sets: each element's first set in `highlight` (-1: none)
    std::vector<int> highlighted(n, -1);
    for (std::size_t k = config_.highlight.size(); k-- > 0;)
      for (myodem::Index i : model.set(config_.highlight[k])) highlighted[i] = static_cast<int>(k);
    std::vector<std::size_t> per_highlight(config_.highlight.size(), 0);
    for (std::size_t i : shown)
      if (highlighted[i] >= 0) ++per_highlight[static_cast<std::size_t>(highlighted[i])];
    // the key's entries (the bonds, each material present, drawn or not,
    // each highlighted set drawn): gnuplot stacks them, a row each, under
    // the title
    std::vector<char> present(std::max<std::size_t>(materials.size(), 1), 0);
    for (std::size_t i = 0; i < n; ++i)
      if (highlighted[i] < 0 || is_hidden(s.material[i])) present[s.material[i] < present.size() ? s.material[i] : 0] = 1;
    const double key_rows =
        static_cast<double>(std::count(present.begin(), present.end(), 1) + (config_.bonds ? 1 : 0) +
                            std::count_if(per_highlight.begin(), per_highlight.end(), [](std::size_t c) { return c > 0; }));

    // bounding box of the spheres (mm)
    constexpr double mm = 1e3;
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    double r_max = 0.0;
    for (std::size_t i : shown) {
      const double p[3] = {s.px[i] * mm, s.py[i] * mm, s.pz[i] * mm};
      const double r = s.radius[i] * mm;
      for (int a = 0; a < 3; ++a) {
        lo[a] = std::min(lo[a], p[a] - r);
        hi[a] = std::max(hi[a], p[a] + r);
      }
      r_max = std::max(r_max, r);
    }
    for (int a = 0; a < 3; ++a)
      if (!std::isfinite(lo[a]) || !std::isfinite(hi[a]))
        throw myodem::Error("an element position is not finite, nothing to draw");
    double extent = 0.0;
    for (int a = 0; a < 3; ++a) extent = std::max(extent, hi[a] - lo[a]);
    if (!(extent > 0)) extent = 1.0;
    // the box: the spheres plus a small margin, at least 10% of the
    // largest span across; the x span at least the y span: gnuplot draws
    // the circles' radius in x units, right with `set view equal xyz` only
    // then
    double centre[3], half[3];
    for (int a = 0; a < 3; ++a) {
      centre[a] = 0.5 * (lo[a] + hi[a]);
      half[a] = std::max(0.5 * (hi[a] - lo[a]) + 0.04 * extent, 0.05 * extent);
    }
    half[0] = std::max(half[0], half[1]);

    // the view: screen right (cos rz, sin rz, 0), screen up
    // (-sin rz cos rx, cos rz cos rx, sin rx), towards the viewer w (gnuplot
    // rotates by rot_z about z, then by rot_x about the screen x axis)
    const double rx = config_.view_rot_x * kPi / 180.0, rz = config_.view_rot_z * kPi / 180.0;
    const double w_dir[3] = {std::sin(rz) * std::sin(rx), -std::cos(rz) * std::sin(rx), std::cos(rx)};

    // gnuplot maps the larger of the x and y spans to 2 units and, at view
    // scale 1, a unit to about (0.55 min(width, height) - 30) / 2 pixels,
    // the box centred on the canvas. Choose the scale that fits the
    // projected box in the canvas, with room for the title, key and tics.
    const double X = 2 * half[0], Y = 2 * half[1], Z = 2 * half[2];
    const double to_units = 2.0 / std::max(X, Y);
    const double box_w = to_units * (std::fabs(X * std::cos(rz)) + std::fabs(Y * std::sin(rz)));
    const double box_d = to_units * (std::fabs(X * std::sin(rz)) + std::fabs(Y * std::cos(rz)));
    const double box_h = std::fabs(box_d * std::cos(rx)) + to_units * std::fabs(Z * std::sin(rx));
    const double W = static_cast<double>(config_.width), H = static_cast<double>(config_.height);
    const double px_per_unit = std::max(0.55 * std::min(W, H) - 30.0, 20.0) / 2.0;
    // 240 px for the title, a key of three rows and the tics (the box is
    // centred, so 120 px above it: the key's box ends about 100 px from the
    // top, and the top tic label reaches a few pixels above the box; with
    // 200 px a side view's top label touched the key); 2 x 18 px more for
    // each further row
    // (at least 30% of the height, for a small picture: height >= 100)
    const double room = std::max(H - 240.0 - 36.0 * std::max(0.0, key_rows - 3.0), 0.3 * H);
    const double view_scale =
        std::clamp(std::min(0.8 * W / (box_w * px_per_unit), room / (box_h * px_per_unit)), 0.02, 3.0);
    const double px_per_mm = px_per_unit * view_scale * to_units;

    // drawn radius: the true one (a third of it with bonds, so that they
    // show), at least 3.5 pixels
    const double sphere_scale = config_.sphere_scale > 0 ? config_.sphere_scale : (config_.bonds ? 0.35 : 1.0);
    const double r_min = 3.5 / px_per_mm;

    // elements far to near (painter's order), shaded towards white with
    // depth
    std::vector<double> depth(n);
    double d_lo = INFINITY, d_hi = -INFINITY;
    for (std::size_t i : shown) {
      depth[i] = mm * (s.px[i] * w_dir[0] + s.py[i] * w_dir[1] + s.pz[i] * w_dir[2]);
      d_lo = std::min(d_lo, depth[i]);
      d_hi = std::max(d_hi, depth[i]);
    }
    std::vector<std::size_t> order = shown;
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return depth[a] < depth[b]; });

    std::vector<std::size_t> per_material(std::max<std::size_t>(materials.size(), 1), 0);
    for (std::size_t i : shown)
      if (highlighted[i] < 0) ++per_material[s.material[i] < per_material.size() ? s.material[i] : 0];
    // and those not drawn, named in the key too (whatever the title says)
    std::vector<std::size_t> hidden_per_material(per_material.size(), 0);
    for (std::size_t i = 0; i < s.size(); ++i)
      if (is_hidden(s.material[i])) ++hidden_per_material[s.material[i] < per_material.size() ? s.material[i] : 0];
    // bonds: all of them (the title), those between two drawn elements
    std::size_t bond_count = 0, bonds_drawn = 0;
    const auto families = model.bond_family_names();
    for (const auto& name : families) {
      const myodem::BondFamily& family = model.find_bond_family(name);
      bond_count += family.size();
      if (!drawn_family(name)) continue;
      for (std::size_t b = 0; b < family.size(); ++b)
        bonds_drawn += !is_hidden(s.material[family.first[b]]) && !is_hidden(s.material[family.second[b]]);
    }

    // the data: block 0 the elements, block 1 the bonds (if drawn)
    {
      File f = create_new(data);
      std::fprintf(f.get(),
                   "# made by myodem ModelPicture at time %.17g s, step %llu\n"
                   "# block 0: elements, far to near for view %g, %g: x y z (mm), radius (mm), drawn radius (mm), "
                   "colour (0xRRGGBB), material\n",
                   ctx.time, static_cast<unsigned long long>(ctx.step), config_.view_rot_x, config_.view_rot_z);
      for (std::size_t i : order) {
        const std::size_t m = s.material[i];
        const unsigned base = highlighted[i] >= 0
                                  ? kHighlightColours[static_cast<std::size_t>(highlighted[i]) % kHighlightCount]
                                  : kColours[m % kColourCount];
        const double fog = d_hi > d_lo ? 0.35 * (d_hi - depth[i]) / (d_hi - d_lo) : 0.0;
        unsigned rgb = 0;
        for (int shift = 16; shift >= 0; shift -= 8) {
          const double c = static_cast<double>((base >> shift) & 0xff);
          rgb |= static_cast<unsigned>(std::lround(c + (255.0 - c) * fog)) << shift;
        }
        const double r = s.radius[i] * mm;
        std::fprintf(f.get(), "%.9g %.9g %.9g %.9g %.9g %u %zu\n", s.px[i] * mm, s.py[i] * mm, s.pz[i] * mm, r,
                     std::max(sphere_scale * r, r_min), rgb, m);
      }
      if (config_.bonds) {
        std::fputs("\n\n# block 1: bonds, one segment each: x y z (mm) of both ends\n", f.get());
        for (const auto& name : families) {
          if (!drawn_family(name)) continue;
          const myodem::BondFamily& family = model.find_bond_family(name);
          for (std::size_t b = 0; b < family.size(); ++b) {
            const auto i = family.first[b], j = family.second[b];
            if (is_hidden(s.material[i]) || is_hidden(s.material[j])) continue;
            std::fprintf(f.get(), "%.9g %.9g %.9g\n%.9g %.9g %.9g\n\n", s.px[i] * mm, s.py[i] * mm, s.pz[i] * mm,
                         s.px[j] * mm, s.py[j] * mm, s.pz[j] * mm);
          }
        }
        if (bonds_drawn == 0) std::fputs("nan nan nan\n", f.get());
      }
      close_checked(f, data);
    }

    std::string title = config_.title;
    if (title.empty())
      title = std::string("model at the ") + moment + " of step '" + ctx.step_label + "' (t = " +
              format("%.6g", ctx.time) + " s): " + std::to_string(n) + " elements, " + std::to_string(bond_count) +
              " bonds" + (config_.hide.empty() ? "" : "; hidden: " + join(config_.hide));
    // too wide for one line (about 8.2 px a character at Sans 12): break at
    // the separator nearest the middle
    int title_lines = 1;
    if (static_cast<double>(title.size()) * 8.2 > 0.95 * static_cast<double>(config_.width) &&
        title.find('\n') == std::string::npos) {
      std::size_t best = std::string::npos;
      for (std::size_t k = 0; k + 1 < title.size(); ++k) {
        const bool separator = (title[k] == ',' || title[k] == ';' || title[k] == ':') && title[k + 1] == ' ';
        const auto distance = [&](std::size_t at) {
          return at > title.size() / 2 ? at - title.size() / 2 : title.size() / 2 - at;
        };
        if (separator && (best == std::string::npos || distance(k) < distance(best))) best = k;
      }
      if (best != std::string::npos) {
        title = title.substr(0, best + 1) + "\n" + title.substr(best + 2);
        title_lines = 2;
      }
    }
    if (title.find('\n') != std::string::npos) title_lines = 2;

    {
      File f = create_new(script);
      const std::string dat = quote(data.filename().string());
      std::string gp;
      gp += "# made by myodem ModelPicture; run `gnuplot " + script.filename().string() +
            "` to redraw (the elements of " + data.filename().string() + " are sorted for this view)\n";
      gp += "set terminal pngcairo size " + std::to_string(config_.width) + "," + std::to_string(config_.height) +
            " enhanced font 'Sans,12'\n";
      gp += "set output " + quote(png.filename().string()) + "\n";
      gp += "set label 1 " + quote(title) + " at screen 0.5, screen 1 offset 0, -1.2 center front noenhanced\n";
      gp += "set view " + format("%.9g", config_.view_rot_x) + ", " + format("%.9g", config_.view_rot_z) + ", " +
            format("%.6g", view_scale) + "\n";
      gp += "set view equal xyz\n";
      gp += "set xyplane relative 0\n";
      gp += "set border 31 lc rgb '#909090' back\n";
      gp += "set grid x y lc rgb '#e4e4e4' back\n";
      gp += "set tics textcolor rgb '#404040' nomirror\n";
      // tics: nice steps at least ~55 px apart along each projected edge;
      // none on an edge too short for two (a thin fiber's x and y)
      const double edge_px[3] = {
          X * px_per_mm * std::hypot(std::cos(rz), std::sin(rz) * std::cos(rx)),
          Y * px_per_mm * std::hypot(std::sin(rz), std::cos(rz) * std::cos(rx)),
          Z * px_per_mm * std::fabs(std::sin(rx))};
      const char* axes[3] = {"x", "y", "z"};
      for (int a = 0; a < 3; ++a) {
        const std::string axis = axes[a];
        gp += "set " + axis + "range [" + format("%.9g", centre[a] - half[a]) + ":" +
              format("%.9g", centre[a] + half[a]) + "]\n";
        const double span = 2 * half[a];
        const double step = nice_step(span * (a == 2 ? 40.0 : 55.0) / std::max(edge_px[a], 1e-9));
        if (std::floor((centre[a] + half[a]) / step) - std::ceil((centre[a] - half[a]) / step) >= 1.0) {
          gp += "set " + axis + "tics " + format("%.9g", step) + "\n";
          // x and y labels away from the tic labels: down, and out to their side
          const char* offset = a == 0 ? " offset -1, -1" : a == 1 ? " offset 1, -1" : "";
          gp += "set " + axis + "label \"" + axis + " (mm)\"" + offset + "\n";
        } else {
          gp += "unset " + axis + "tics\n";
        }
      }
      gp += "set zlabel rotate parallel\n";
      gp += "set key at screen 0.5, screen " + format("%.4f", 1.0 - (34.0 + 18.0 * (title_lines - 1)) / H) +
            " center top vertical box opaque noenhanced samplen 1.2 width 1\n";
      gp += "set style fill solid 1.0 " +
            std::string(px_per_mm * sphere_scale * r_max >= 3.0 ? "border lc rgb '#303030'" : "noborder") + "\n";
      gp += "splot ";
      if (config_.bonds)
        gp += dat + " index 1 using 1:2:3 with lines lw 0.6 lc rgb '#8c8c8c' notitle, \\\n      ";
      gp += dat + " index 0 using 1:2:3:5:6 with circles lw 0.5 lc rgb variable notitle";
      if (config_.bonds)
        gp += ", \\\n      keyentry with lines lw 1 lc rgb '#8c8c8c' title " +
              quote("bonds (" + std::to_string(bonds_drawn) + ")");
      // a point in the key: pt 7 filled, pt 6 open
      auto key_point = [&gp](int point_type, unsigned rgb, const std::string& title) {
        char colour[16];
        std::snprintf(colour, sizeof colour, "#%06x", rgb);
        gp += ", \\\n      keyentry with points pt " + std::to_string(point_type) + " ps 2 lc rgb '" +
              std::string(colour) + "' title " + quote(title);
      };
      auto material_name = [&materials](std::size_t m) { return m < materials.size() ? materials[m].name : "?"; };
      for (std::size_t m = 0; m < per_material.size(); ++m)
        if (per_material[m] > 0)
          key_point(7, kColours[m % kColourCount], material_name(m) + " (" + std::to_string(per_material[m]) + ")");
      for (std::size_t k = 0; k < per_highlight.size(); ++k)
        if (per_highlight[k] > 0)
          key_point(7, kHighlightColours[k % kHighlightCount],
                    "set " + config_.highlight[k] + " (" + std::to_string(per_highlight[k]) + ")");
      for (std::size_t m = 0; m < hidden_per_material.size(); ++m)
        if (hidden_per_material[m] > 0)
          key_point(6, 0xb0b0b0,
                    material_name(m) + " (" + std::to_string(hidden_per_material[m]) + ", not drawn)");
      gp += "\n";
      std::fputs(gp.c_str(), f.get());
      close_checked(f, script);
    }

    run_gnuplot(script, png);
  }

  static void run_gnuplot(const fs::path& script, const fs::path& png) {
    const std::string command = "cd " + shell_quote(script.parent_path().empty() ? "." : script.parent_path().string()) +
                                " && gnuplot " + shell_quote(script.filename().string()) + " 2>&1";
    std::FILE* pipe = popen(command.c_str(), "r");
    if (!pipe) throw myodem::Error("cannot run gnuplot: " + std::string(std::strerror(errno)));
    std::string output;
    char buffer[1024];
    while (std::size_t k = std::fread(buffer, 1, sizeof buffer, pipe)) output.append(buffer, k);
    const int status = pclose(pipe);
    const bool ok = status != -1 && WIFEXITED(status) && WEXITSTATUS(status) == 0;
    if (!ok || !fs::exists(png)) {
      if (output.size() > 2000) output = output.substr(0, 2000) + "...";
      throw myodem::Error("gnuplot failed on '" + script.string() + "' (exit status " +
                          std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : status) + ")" +
                          (output.empty() ? "" : ": " + output));
    }
  }

  bool is_hidden(std::size_t material) const { return material < hidden_.size() && hidden_[material]; }

  ModelPictureConfig config_;
  std::vector<bool> hidden_;  // per material id
  bool drawn_end_ = false;
};

myodem::PluginDescriptor descriptor() {
  myodem::PluginDescriptor d;
  d.name = "ModelPicture";
  d.summary = "a PNG picture of the model (3D view, colours by material), drawn by gnuplot";
  d.doc =
      "Draws the elements as dots coloured by material, with a legend of the "
      "material names, in a 3D view with equal scales on the three axes "
      "(gnuplot splot, pngcairo), and the bonds as thin grey lines if asked. "
      "Drawn when the plugin starts, i.e. on the built model (when=start), at "
      "the end of its last Step (end) or both (both: <stem>_start.png and "
      "<stem>_end.png). The data (.dat) and the gnuplot script (.gp) are "
      "written beside the PNG, so the picture can be redrawn or restyled. "
      "Needs gnuplot (Debian package gnuplot-nox). Nothing is overwritten.";
  d.phases = myodem::phases_of<ModelPicture>();  // none: draws in init and finish
  d.params = {
      myodem::path_param("file", "model.png", "PNG file, relative to the run folder"),
      myodem::choice_param("when", "start", {"start", "end", "both"},
                           "draw the model when the plugin starts, at the end of its last Step, or both"),
      myodem::string_param("title", "", "title of the picture; empty: time, element and bond counts"),
      myodem::real_param("view_rot_x", "75", "deg",
                         "gnuplot `set view` rotation about the screen x axis (0: from above, 90: side view)"),
      myodem::real_param("view_rot_z", "30", "deg", "gnuplot `set view` rotation about the z axis"),
      myodem::int_param("width", "800", "picture width in pixels"),
      myodem::int_param("height", "1000", "picture height in pixels"),
      myodem::bool_param("bonds", "false", "draw every bond as a thin line (for small models)"),
      myodem::real_param("sphere_scale", "0", "1",
                         "drawn radius / element radius; 0: 1 (true size), 0.35 with bonds"),
      myodem::string_param("hide", "",
                           "comma-separated materials not to draw (e.g. epimysium, to show the fibers)"),
      myodem::string_param("bond_families", "",
                           "with bonds: comma-separated bond families whose bonds are drawn (e.g. fiber); "
                           "empty: all"),
      myodem::string_param("highlight", "",
                           "comma-separated sets drawn in their own colours (yellow, green, ...), e.g. an "
                           "activation area; an element in several takes the first's; empty: none"),
  };
  d.create = [](const Params& p) { return std::make_unique<ModelPicture>(p); };
  return d;
}

}  // namespace

MYODEM_PLUGIN_LIBRARY(modelpicture) { registry.add(descriptor()); }
