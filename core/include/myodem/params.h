// myodem SDK: plugin parameters.
//
// A plugin states its parameters once, as a table of ParamSpec rows (name,
// type, default, unit, doc). The same table drives XML validation,
// `myodem describe`, `myodem schema` and the docs. The host parses the XML
// attributes against the table before anything runs; the plugin then reads
// typed values from Params in its constructor and checks its own ranges,
// throwing ParamError(name, "why") for a bad value.
#pragma once

#include <map>
#include <string>
#include <utility>
#include <vector>

#include "myodem/error.h"

namespace myodem {

enum class ParamType {
  Real,          // a number; arithmetic allowed ("2*0.3e-3", "${r}*2")
  Integer,       // a whole number
  Bool,          // true/false/1/0
  String,        // free text
  Choice,        // one of ParamSpec::choices
  SetName,       // the name of an element set defined earlier
  FamilyName,    // the name of a bond family defined earlier
  QuantityName,  // the name of a published quantity (or a number, see below)
  QuantityList,  // comma-separated quantity names
  Path,          // a file or folder name
};

const char* to_string(ParamType type);

struct ParamSpec {
  std::string name;
  ParamType type = ParamType::Real;
  bool required = false;
  std::string default_value;  // as written in XML; empty when required
  std::string unit;           // SI unit, "1" for dimensionless, "" for none
  std::string doc;            // one line
  std::vector<std::string> choices;  // Choice only
  // QuantityName only: a plain number is accepted too (a constant).
  bool number_allowed = false;
};

// Helpers to write parameter tables compactly.
ParamSpec real_param(std::string name, std::string default_value,
                     std::string unit, std::string doc);
ParamSpec required_real(std::string name, std::string unit, std::string doc);
ParamSpec int_param(std::string name, std::string default_value,
                    std::string doc);
ParamSpec bool_param(std::string name, std::string default_value,
                     std::string doc);
ParamSpec string_param(std::string name, std::string default_value,
                       std::string doc);
ParamSpec choice_param(std::string name, std::string default_value,
                       std::vector<std::string> choices, std::string doc);
ParamSpec set_param(std::string name, std::string default_value,
                    std::string doc);
ParamSpec family_param(std::string name, std::string default_value,
                       std::string doc);
ParamSpec quantity_param(std::string name, std::string default_value,
                         std::string unit, std::string doc,
                         bool number_allowed);
ParamSpec quantity_list_param(std::string name, std::string default_value,
                              std::string doc);
ParamSpec path_param(std::string name, std::string default_value,
                     std::string doc);

// A parsed parameter value.
struct ParamValue {
  std::string text;      // after ${} substitution
  double real = 0.0;     // Real, Integer, Bool (0/1), numeric QuantityName
  long long integer = 0; // Integer, Bool
  bool is_number = false;
  bool given = false;    // written in the XML (false: the default)
  int line = 0;          // XML line of the element
  ParamType type = ParamType::String;  // its ParamSpec's (the accessors check it)
};

// The parameters of one plugin instance, already type-checked by the host.
class Params {
 public:
  Params() = default;
  Params(std::string element, std::map<std::string, ParamValue> values)
      : element_(std::move(element)), values_(std::move(values)) {}

  // Each accessor throws an internal error naming the plugin and the
  // parameter when the table declares another type: real() reads a Real,
  // an Integer, a Bool or a QuantityName holding a number (is_number());
  // integer() an Integer or a Bool; flag() a Bool; text() any.
  double real(const std::string& name) const;
  long long integer(const std::string& name) const;
  bool flag(const std::string& name) const;
  const std::string& text(const std::string& name) const;
  // Comma-separated list (QuantityList), entries trimmed, empty ones dropped.
  std::vector<std::string> list(const std::string& name) const;
  // True if the attribute was written in the XML.
  bool given(const std::string& name) const;
  // True if a QuantityName parameter holds a plain number.
  bool is_number(const std::string& name) const;
  const std::string& element() const { return element_; }
  const std::map<std::string, ParamValue>& values() const { return values_; }

  // A Path parameter naming a file or folder inside the run folder: throws
  // ParamError if it is empty, absolute, or climbs out with '..'.
  std::string run_relative_path(const std::string& name) const;

  // Range checks that throw ParamError with a clear message.
  double positive(const std::string& name) const;      // > 0
  double non_negative(const std::string& name) const;  // >= 0
  double in_range(const std::string& name, double lo, double hi) const;

 private:
  const ParamValue& get(const std::string& name) const;
  std::string element_;
  std::map<std::string, ParamValue> values_;
};

}  // namespace myodem
