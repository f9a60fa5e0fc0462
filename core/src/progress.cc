// Progress display.
#include "progress.h"

#include <cmath>

namespace myodem {

Progress::Progress(std::FILE* out, bool terminal, double plain_interval_s)
    : out_(out), terminal_(terminal), interval_(terminal ? 0.2 : plain_interval_s) {}

std::string Progress::format_duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "--:--";
  const long s = static_cast<long>(seconds + 0.5);
  char buffer[32];
  if (s >= 3600) std::snprintf(buffer, sizeof buffer, "%ld:%02ld:%02ld", s / 3600, (s / 60) % 60, s % 60);
  else std::snprintf(buffer, sizeof buffer, "%ld:%02ld", s / 60, s % 60);
  return buffer;
}

void Progress::begin(const std::string& label, std::uint64_t total_steps, double start_time, double duration) {
  label_ = label;
  unit_ = "steps";
  total_ = total_steps;
  start_time_ = start_time;
  duration_ = duration;
  wall_start_ = last_print_ = std::chrono::steady_clock::now();
  if (out_ && !terminal_)
    std::fprintf(out_, "step '%s': %llu time steps, %g s simulated\n", label.c_str(),
                 static_cast<unsigned long long>(total_steps), duration);
}

void Progress::begin_levels(const std::string& label, const std::string& solver, std::uint64_t levels,
                            double start_time, double duration) {
  label_ = label;
  unit_ = "levels";
  total_ = levels;
  start_time_ = start_time;
  duration_ = duration;
  wall_start_ = last_print_ = std::chrono::steady_clock::now();
  if (out_ && !terminal_)
    std::fprintf(out_, "step '%s': %llu load levels (solver %s), %g s of controls\n", label.c_str(),
                 static_cast<unsigned long long>(levels), solver.c_str(), duration);
}

void Progress::report(std::uint64_t done, double time, bool final_line) {
  const auto now = std::chrono::steady_clock::now();
  const double since_print = std::chrono::duration<double>(now - last_print_).count();
  if (!final_line && since_print < interval_) return;
  last_print_ = now;
  const double wall = std::chrono::duration<double>(now - wall_start_).count();
  const double rate = wall > 0 ? done / wall : 0.0;
  const double fraction = total_ ? static_cast<double>(done) / total_ : 1.0;
  const double eta = rate > 0 ? (total_ - done) / rate : NAN;
  char line[256];
  std::snprintf(line, sizeof line, "%-10s %5.1f%%  t=%.4g/%.4g s  %.3g %s/s  ETA %s", label_.c_str(),
                100.0 * fraction, time - start_time_, duration_, rate, unit_.c_str(),
                final_line ? "done" : format_duration(eta).c_str());
  if (terminal_) std::fprintf(out_, "\r%s\033[K%s", line, final_line ? "\n" : "");
  else std::fprintf(out_, "%s\n", line);
  std::fflush(out_);
}

void Progress::end(std::uint64_t done, double time) {
  if (out_) report(done, time, true);
}

}  // namespace myodem
