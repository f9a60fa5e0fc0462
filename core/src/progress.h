// Progress of a long run: a live line on a terminal (percent, simulated
// time, steps/s, ETA), plain periodic lines otherwise (logs, cluster jobs).
#pragma once

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <string>

namespace myodem {

class Progress {
 public:
  // `terminal`: redraw one line in place; otherwise print a line every
  // `plain_interval_s` seconds of wall time. `out` null: silent.
  Progress(std::FILE* out, bool terminal, double plain_interval_s = 10.0);
  void begin(const std::string& label, std::uint64_t total_steps, double start_time, double duration);
  // A static solve (relax, newton): `levels` load levels instead of time steps.
  void begin_levels(const std::string& label, const std::string& solver, std::uint64_t levels, double start_time,
                    double duration);
  // After each converged load level.
  void level_done(std::uint64_t levels_done, double time) {
    if (out_) report(levels_done, time, false);
  }
  // Cheap to call every step: looks at the clock only every 256 calls.
  void tick(std::uint64_t steps_done, double time) {
    if (out_ && ((steps_done & 255u) == 0)) report(steps_done, time, false);
  }
  void end(std::uint64_t steps_done, double time);

  static std::string format_duration(double seconds);

 private:
  void report(std::uint64_t steps_done, double time, bool final_line);
  std::FILE* out_;
  bool terminal_;
  double interval_;
  std::string label_;
  std::string unit_ = "steps";
  std::uint64_t total_ = 0;
  double start_time_ = 0, duration_ = 0;
  std::chrono::steady_clock::time_point wall_start_, last_print_;
};

}  // namespace myodem
