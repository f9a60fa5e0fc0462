// Numbers and arithmetic in attributes, through muparser.
#pragma once

#include <map>
#include <string>

namespace myodem {

// A plain number ("0.3e-3") or an arithmetic expression ("2*0.3e-3",
// "0.56*134e-3", "pi/9"). Throws Error("bad number 'text': why").
double evaluate_number(const std::string& text);

// An expression of named variables (sweep table columns, plot references).
double evaluate_expression(const std::string& text,
                           const std::map<std::string, double>& variables);

// The text of a double that reads back to the same value (%.17g trimmed).
std::string format_number(double value);

}  // namespace myodem
