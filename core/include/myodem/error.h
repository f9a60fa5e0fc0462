// myodem SDK: errors.
//
// Every error a user can cause names where it comes from. Plugins throw
// ParamError (a parameter's value is wrong) or Error (anything else); the host
// adds the file, line and element before showing it:
//   experiment.xml:12: <BondSpring>: attribute 'young_modulus': must be > 0, got -3
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

namespace myodem {

// Any error of myodem; what() is the full message shown to the user.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

// A parameter of a plugin has an unusable value. The host prefixes
// "file:line: <Element>: attribute 'name': ".
class ParamError : public Error {
 public:
  ParamError(std::string param, const std::string& message)
      : Error(message), param_(std::move(param)) {}
  const std::string& param() const { return param_; }

 private:
  std::string param_;
};

// An error located in an input file, fully formatted.
class InputError : public Error {
 public:
  InputError(std::string file, int line, std::string element,
             std::string attribute, std::string message);
  const std::string& file() const { return file_; }
  int line() const { return line_; }
  const std::string& element() const { return element_; }
  const std::string& attribute() const { return attribute_; }
  const std::string& detail() const { return detail_; }

 private:
  std::string file_, element_, attribute_, detail_;
  int line_;
};

// A run that had to stop (NaN, runaway energy): the run folder keeps what was
// written and run.json says why.
class RunFailure : public Error {
 public:
  using Error::Error;
};

// Returns the candidate nearest to `word` (edit distance), or "" if none is
// reasonably close. Used for "did you mean ...?" hints.
std::string nearest_name(const std::string& word,
                         const std::vector<std::string>& candidates);

// " (did you mean 'x'?)" or "" when nothing is close.
std::string did_you_mean(const std::string& word,
                         const std::vector<std::string>& candidates);

}  // namespace myodem
