// myodem SDK: an arithmetic expression of named variables, compiled once and
// evaluated many times (e.g. once per element in a build plugin).
//
// The syntax is muparser's, as in the host's attributes: + - * / ^, unary
// minus, comparisons < <= > >= == != (1 or 0), && ||, the conditional
// a ? b : c, sin cos tan asin acos atan sinh cosh tanh exp ln log10 sqrt abs
// min max, and the constant pi. Only the names given to the constructor are
// variables; any other name is an error.
//
// Added in SDK 0.1.0 without a new ABI version (a class, no change to the
// types of plugin.h): a plugin that uses it needs a host from the commit
// that added it on.
#pragma once

#include <memory>
#include <span>
#include <string>
#include <vector>

namespace myodem {

class Expression {
 public:
  // Throws Error("bad expression 'text': why (its variables: ...)") for a
  // syntax error, a name that is not a variable, or an empty text.
  Expression(const std::string& text, const std::vector<std::string>& variables);
  ~Expression();
  // A moved-from Expression may only be destroyed or assigned to.
  Expression(Expression&&) noexcept;
  Expression& operator=(Expression&&) noexcept;
  Expression(const Expression&) = delete;
  Expression& operator=(const Expression&) = delete;

  // The value with values[k] for variables[k] (as many values as
  // variables, else Error). Not thread-safe: one Expression per thread.
  double operator()(std::span<const double> values) const;

  const std::string& text() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace myodem
