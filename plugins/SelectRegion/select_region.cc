// SelectRegion: defines a named set of the elements, or of the whole fibers,
// whose position satisfies an expression of x, y, z. See README.md.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "myodem/expression.h"
#include "myodem/plugin.h"

namespace {

using myodem::Index;

// the expression's variables, in this order
const std::vector<std::string> kVariables = {"x", "y", "z", "xmin", "xmax", "ymin", "ymax", "zmin", "zmax"};

std::string mm(double metres) {
  char text[32];
  std::snprintf(text, sizeof text, "%.4g", metres * 1e3);
  return text;
}

// the extent of points added one by one: xmin, xmax, ymin, ymax, zmin, zmax
struct Extent {
  std::array<double, 6> b = {INFINITY, -INFINITY, INFINITY, -INFINITY, INFINITY, -INFINITY};
  void add(const double p[3]) {
    for (int a = 0; a < 3; ++a) {
      b[2 * a] = std::min(b[2 * a], p[a]);
      b[2 * a + 1] = std::max(b[2 * a + 1], p[a]);
    }
  }
  std::string text() const {
    return "x " + mm(b[0]) + ".." + mm(b[1]) + ", y " + mm(b[2]) + ".." + mm(b[3]) + ", z " + mm(b[4]) + ".." +
           mm(b[5]) + " mm";
  }
};

class SelectRegion final : public myodem::Plugin {
 public:
  explicit SelectRegion(const myodem::Params& p)
      : name_(p.text("name")), of_(p.text("of")), whole_fibers_(p.text("select") == "fibers"),
        where_(compile(p.text("where"))) {
    if (name_.empty()) throw myodem::ParamError("name", "must not be empty");
    if (name_.find(',') != std::string::npos)
      throw myodem::ParamError("name", "'" + name_ + "' has a comma: set names are listed with commas elsewhere");
    if (name_ == "*") throw myodem::ParamError("name", "'*' means every element where a set is asked for");
  }

  void declare(myodem::Declarations& d) const override { d.creates_set(name_); }

  void build(myodem::Context& ctx) override {
    myodem::Model& model = ctx.model;
    const myodem::State& s = model.state();
    const std::size_t n = model.element_count();
    // the candidates: the set `of` (checked when the file was read), or
    // every element
    const std::vector<std::uint8_t> candidate =
        every_element() ? std::vector<std::uint8_t>(n, 1) : myodem::set_mask(model, of_);
    // the candidates' extent, for the expression's xmin ... zmax
    Extent box;
    std::size_t candidates = 0;
    for (std::size_t e = 0; e < n; ++e) {
      if (!candidate[e]) continue;
      ++candidates;
      const double p[3] = {s.px[e], s.py[e], s.pz[e]};
      box.add(p);
    }
    if (candidates == 0)
      throw myodem::Error("SelectRegion '" + name_ + "': " +
                          (every_element() ? std::string("the model has no elements yet (write it after a builder)")
                                       : "set '" + of_ + "' (of) is empty"));
    auto inside = [&](double x, double y, double z) {
      const double v[9] = {x, y, z, box.b[0], box.b[1], box.b[2], box.b[3], box.b[4], box.b[5]};
      const double value = where_(v);
      if (!std::isfinite(value))
        throw myodem::Error("SelectRegion '" + name_ + "': where='" + where_.text() + "' is not finite at (" +
                            mm(x) + ", " + mm(y) + ", " + mm(z) + ") mm");
      return value != 0.0;
    };

    std::vector<Index> selected;
    // select="fibers": the fibers tried, and their centres' extent (for the
    // message of an empty region)
    std::size_t fibers_tried = 0;
    Extent centres;
    if (!whole_fibers_) {
      for (std::size_t e = 0; e < n; ++e)
        if (candidate[e] && inside(s.px[e], s.py[e], s.pz[e])) selected.push_back(static_cast<Index>(e));
    } else {
      const auto& fibers = model.fibers();
      if (fibers.empty())
        throw myodem::Error("SelectRegion '" + name_ +
                            "': select=\"fibers\" but the model has no fibers (a builder defines them)");
      std::vector<std::uint8_t> in(n, 0);
      for (const auto& fiber : fibers) {
        if (fiber.empty()) continue;
        // the fiber's centre: the mean position of its elements
        double c[3] = {0, 0, 0};
        for (Index e : fiber) {
          c[0] += s.px[e];
          c[1] += s.py[e];
          c[2] += s.pz[e];
        }
        const double inv = 1.0 / static_cast<double>(fiber.size());
        for (double& coordinate : c) coordinate *= inv;
        centres.add(c);
        ++fibers_tried;
        if (!inside(c[0], c[1], c[2])) continue;
        for (Index e : fiber)
          if (candidate[e]) in[e] = 1;
      }
      for (std::size_t e = 0; e < n; ++e)
        if (in[e]) selected.push_back(static_cast<Index>(e));
    }
    if (selected.empty()) {
      const std::string from = every_element() ? std::string("every element") : "set '" + of_ + "'";
      throw myodem::Error(
          "SelectRegion '" + name_ + "': where='" + where_.text() + "' selects " +
          (whole_fibers_ ? "no fiber of the " + std::to_string(fibers_tried) + " (their centres: " + centres.text() +
                               "; the " + std::to_string(candidates) + " candidate elements of " + from + ": " +
                               box.text() + ")"
                         : "no element of the " + std::to_string(candidates) + " candidates (" + from + ", " +
                               box.text() + ")"));
    }
    model.define_set(name_, std::move(selected));
  }

 private:
  bool every_element() const { return of_ == "*"; }

  static myodem::Expression compile(const std::string& text) {
    try {
      return myodem::Expression(text, kVariables);
    } catch (const myodem::Error& e) {
      throw myodem::ParamError("where", e.what());
    }
  }

  std::string name_, of_;
  bool whole_fibers_ = false;
  myodem::Expression where_;
};

myodem::PluginDescriptor descriptor() {
  myodem::PluginDescriptor d;
  d.name = "SelectRegion";
  d.summary = "a named set of the elements, or whole fibers, whose position satisfies an expression";
  d.doc =
      "Defines the set `name`: the elements of the set `of` (every element: *) whose position, "
      "when it builds, makes `where` non-zero; with select=\"fibers\", every element of `of` in a "
      "fiber whose centre (the mean position of its elements) does. `where` is an expression of x, "
      "y, z (m) and of the candidates' extent xmin, xmax, ymin, ymax, zmin, zmax (m), e.g. "
      "\"z > (zmin + zmax) / 2\" (in an XML attribute write < as &lt; and && as &amp;&amp;; a --set value "
      "as it is). "
      "Write it in a build Step after the builder; an ActiveFiberLaw "
      "with set=\"name\" then activates only that region (activation areas, fiber types).";
  d.phases = myodem::phases_of<SelectRegion>();
  d.params = {
      myodem::string_param("name", "", "name of the set defined (required, no comma)"),
      myodem::string_param("where", "",
                           "expression of x, y, z and xmin ... zmax (m), non-zero inside, e.g. "
                           "\"z > (zmin + zmax) / 2\" (in XML, &lt; for < and &amp;&amp; for &&)"),
      myodem::set_param("of", "*", "the set the elements are chosen from (*: every element)"),
      myodem::choice_param("select", "elements", {"elements", "fibers"},
                           "elements: each element by its position; fibers: whole fibers, by their centre"),
  };
  d.params[0].required = true;
  d.params[0].default_value.clear();
  d.params[1].required = true;
  d.params[1].default_value.clear();
  d.create = [](const myodem::Params& p) -> std::unique_ptr<myodem::Plugin> {
    return std::make_unique<SelectRegion>(p);
  };
  return d;
}

}  // namespace

MYODEM_PLUGIN_LIBRARY(select_region) { registry.add(descriptor()); }
