// Errors and "did you mean" hints.
#include "myodem/error.h"

#include <algorithm>
#include <sstream>

namespace myodem {

namespace {
std::string format_location(const std::string& file, int line,
                            const std::string& element,
                            const std::string& attribute,
                            const std::string& message) {
  std::ostringstream out;
  out << file;
  if (line > 0) out << ':' << line;
  out << ": ";
  if (!element.empty()) out << '<' << element << ">: ";
  if (!attribute.empty()) out << "attribute '" << attribute << "': ";
  out << message;
  return out.str();
}

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const bool same = std::tolower(a[i - 1]) == std::tolower(b[j - 1]);
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (same ? 0 : 1)});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}
}  // namespace

InputError::InputError(std::string file, int line, std::string element,
                       std::string attribute, std::string message)
    : Error(format_location(file, line, element, attribute, message)),
      file_(std::move(file)),
      element_(std::move(element)),
      attribute_(std::move(attribute)),
      detail_(std::move(message)),
      line_(line) {}

std::string nearest_name(const std::string& word,
                         const std::vector<std::string>& candidates) {
  std::string best;
  std::size_t best_distance = std::string::npos;
  for (const auto& candidate : candidates) {
    const std::size_t d = edit_distance(word, candidate);
    if (d < best_distance) {
      best_distance = d;
      best = candidate;
    }
  }
  // close enough: at most a third of the letters wrong (and at least 1 allowed)
  const std::size_t allowed = std::max<std::size_t>(2, word.size() / 3);
  if (best.empty() || best_distance > allowed) return "";
  return best;
}

std::string did_you_mean(const std::string& word,
                         const std::vector<std::string>& candidates) {
  const std::string best = nearest_name(word, candidates);
  return best.empty() ? std::string() : " (did you mean '" + best + "'?)";
}

}  // namespace myodem
