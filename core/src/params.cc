// Parameter tables and typed access to parsed values.
#include "myodem/params.h"

#include <cmath>
#include <filesystem>
#include <sstream>

namespace myodem {

const char* to_string(ParamType type) {
  switch (type) {
    case ParamType::Real: return "real";
    case ParamType::Integer: return "integer";
    case ParamType::Bool: return "bool";
    case ParamType::String: return "string";
    case ParamType::Choice: return "choice";
    case ParamType::SetName: return "set";
    case ParamType::FamilyName: return "family";
    case ParamType::QuantityName: return "quantity";
    case ParamType::QuantityList: return "quantity-list";
    case ParamType::Path: return "path";
  }
  return "?";
}

namespace {
ParamSpec make(std::string name, ParamType type, std::string default_value,
               std::string unit, std::string doc, bool required = false) {
  ParamSpec spec;
  spec.name = std::move(name);
  spec.type = type;
  spec.required = required;
  spec.default_value = std::move(default_value);
  spec.unit = std::move(unit);
  spec.doc = std::move(doc);
  return spec;
}
}  // namespace

ParamSpec real_param(std::string name, std::string default_value,
                     std::string unit, std::string doc) {
  return make(std::move(name), ParamType::Real, std::move(default_value),
              std::move(unit), std::move(doc));
}
ParamSpec required_real(std::string name, std::string unit, std::string doc) {
  return make(std::move(name), ParamType::Real, "", std::move(unit),
              std::move(doc), true);
}
ParamSpec int_param(std::string name, std::string default_value,
                    std::string doc) {
  return make(std::move(name), ParamType::Integer, std::move(default_value),
              "1", std::move(doc));
}
ParamSpec bool_param(std::string name, std::string default_value,
                     std::string doc) {
  return make(std::move(name), ParamType::Bool, std::move(default_value), "",
              std::move(doc));
}
ParamSpec string_param(std::string name, std::string default_value,
                       std::string doc) {
  return make(std::move(name), ParamType::String, std::move(default_value), "",
              std::move(doc));
}
ParamSpec choice_param(std::string name, std::string default_value,
                       std::vector<std::string> choices, std::string doc) {
  ParamSpec spec = make(std::move(name), ParamType::Choice,
                        std::move(default_value), "", std::move(doc));
  spec.choices = std::move(choices);
  return spec;
}
ParamSpec set_param(std::string name, std::string default_value,
                    std::string doc) {
  const bool required = default_value.empty();
  return make(std::move(name), ParamType::SetName, std::move(default_value), "",
              std::move(doc), required);
}
ParamSpec family_param(std::string name, std::string default_value,
                       std::string doc) {
  const bool required = default_value.empty();
  return make(std::move(name), ParamType::FamilyName, std::move(default_value),
              "", std::move(doc), required);
}
ParamSpec quantity_param(std::string name, std::string default_value,
                         std::string unit, std::string doc,
                         bool number_allowed) {
  const bool required = default_value.empty();
  ParamSpec spec = make(std::move(name), ParamType::QuantityName,
                        std::move(default_value), std::move(unit),
                        std::move(doc), required);
  spec.number_allowed = number_allowed;
  return spec;
}
ParamSpec quantity_list_param(std::string name, std::string default_value,
                              std::string doc) {
  return make(std::move(name), ParamType::QuantityList,
              std::move(default_value), "", std::move(doc));
}
ParamSpec path_param(std::string name, std::string default_value,
                     std::string doc) {
  const bool required = default_value.empty();
  return make(std::move(name), ParamType::Path, std::move(default_value), "",
              std::move(doc), required);
}

const ParamValue& Params::get(const std::string& name) const {
  auto it = values_.find(name);
  if (it == values_.end())
    throw Error("internal: plugin <" + element_ + "> reads parameter '" + name +
                "' that its table does not declare");
  return it->second;
}

namespace {
// the plugin read a parameter with an accessor of another type: a bug in
// the plugin, not in the XML
[[noreturn]] void wrong_accessor(const std::string& element, const std::string& name, const ParamValue& v,
                                 const char* accessor, const char* use) {
  throw Error("internal: plugin <" + element + "> reads parameter '" + name + "', declared " + to_string(v.type) +
              ", with " + accessor + "; use " + use);
}
}  // namespace

double Params::real(const std::string& name) const {
  const ParamValue& v = get(name);
  switch (v.type) {
    case ParamType::Real:
    case ParamType::Integer:
    case ParamType::Bool:
      return v.real;
    case ParamType::QuantityName:
      if (v.is_number) return v.real;
      throw Error("internal: plugin <" + element_ + "> reads parameter '" + name + "' with real(), but it names " +
                  "the quantity '" + v.text + "'; check is_number() first");
    default:
      wrong_accessor(element_, name, v, "real()", "text()");
  }
}
long long Params::integer(const std::string& name) const {
  const ParamValue& v = get(name);
  if (v.type == ParamType::Integer || v.type == ParamType::Bool) return v.integer;
  wrong_accessor(element_, name, v, "integer()", v.type == ParamType::Real ? "real()" : "text()");
}
bool Params::flag(const std::string& name) const {
  const ParamValue& v = get(name);
  if (v.type == ParamType::Bool) return v.integer != 0;
  wrong_accessor(element_, name, v, "flag()", v.type == ParamType::Real ? "real()" : "integer() or text()");
}
const std::string& Params::text(const std::string& name) const {
  return get(name).text;
}
bool Params::given(const std::string& name) const { return get(name).given; }
bool Params::is_number(const std::string& name) const {
  return get(name).is_number;
}

std::vector<std::string> Params::list(const std::string& name) const {
  std::vector<std::string> items;
  std::stringstream in(get(name).text);
  std::string item;
  while (std::getline(in, item, ',')) {
    const auto b = item.find_first_not_of(" \t\n");
    if (b == std::string::npos) continue;
    const auto e = item.find_last_not_of(" \t\n");
    items.push_back(item.substr(b, e - b + 1));
  }
  return items;
}

namespace {
std::string number_text(double v) {
  std::ostringstream out;
  out.precision(12);
  out << v;
  return out.str();
}
}  // namespace

std::string Params::run_relative_path(const std::string& name) const {
  const std::string& text = get(name).text;
  const std::filesystem::path path(text);
  if (text.empty() || !path.has_filename())
    throw ParamError(name, "must name a file or folder, got '" + text + "'");
  if (path.has_root_path()) throw ParamError(name, "must be relative to the run folder, got '" + text + "'");
  for (const auto& part : path)
    if (part == "..") throw ParamError(name, "must stay inside the run folder (no '..'), got '" + text + "'");
  return text;
}

double Params::positive(const std::string& name) const {
  const double v = real(name);
  if (!(v > 0.0)) throw ParamError(name, "must be > 0, got " + number_text(v));
  return v;
}
double Params::non_negative(const std::string& name) const {
  const double v = real(name);
  if (!(v >= 0.0)) throw ParamError(name, "must be >= 0, got " + number_text(v));
  return v;
}
double Params::in_range(const std::string& name, double lo, double hi) const {
  const double v = real(name);
  if (!(v >= lo && v <= hi))
    throw ParamError(name, "must be in [" + number_text(lo) + ", " +
                               number_text(hi) + "], got " + number_text(v));
  return v;
}

}  // namespace myodem
