// One run of an experiment: the build steps, then the time loop of each
// time step as a flat list of named, timed phases (README.md, "How it works").
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <set>
#include <memory>
#include <string>
#include <vector>

#include "contacts.h"
#include "experiment.h"
#include "progress.h"

namespace myodem {

enum class HostPhase : int {
  kBuild,
  kInit,
  kBeginStep,
  kClearForces,
  kContacts,
  kPreForce,
  kForce,
  kPostForce,
  kSolve,  // relax: residual, damping, masses; newton: tangent assembly and linear solves
  kIntegrate,
  kEndOfStep,
  kChecks,
  kCount
};
const char* host_phase_name(HostPhase phase);

struct StepRecord {
  std::string label;
  bool timed = false;
  double start_time = 0, end_time = 0;  // s
  std::uint64_t steps = 0;
  double time_step = 0;                  // s
  bool auto_time_step = false;
  double wall_seconds = 0;
  std::string solver;                        // dynamic | relax (time steps)
  std::uint64_t iterations = 0;              // relax: relaxation iterations; newton: Newton iterations
  std::uint64_t force_evaluations = 0;       // newton: force evaluations (line search included)
  std::uint64_t factorizations = 0;          // newton: sparse LDL^T factorisations
  double solver_seconds = 0;                 // newton: assembly and linear solves (wall)
  std::map<std::string, double> quantities;  // every quantity at the step's end
  double quasi_static() const {
    auto it = quantities.find("quasi_static");
    return it == quantities.end() ? 0.0 : it->second;
  }
};

struct RunRecord {
  std::string status = "running";  // running | completed | failed | interrupted
  std::string message;
  int signal = 0;  // the signal that interrupted the run (SIGINT, SIGTERM)
  // where a failed or interrupted run stopped
  std::string failed_step;
  std::uint64_t failed_at_step = 0;
  double failed_at_time = 0;
  long long failed_element = -1;
  std::vector<StepRecord> steps;
  std::map<std::string, std::string> quantity_units;  // of every quantity recorded in steps
  std::array<double, static_cast<int>(HostPhase::kCount)> phase_seconds{};
  // the plugin phases of the time steps, by plugin: the phase, "<Name
  // attribute=...> (line N)" and its seconds (timed on the same steps as the
  // phases), by phase, then in document order
  struct PluginSeconds {
    HostPhase phase;
    std::string plugin;
    double seconds = 0;
    std::string where;  // "file:line: <Element>: ", for the messages of its exceptions
  };
  std::vector<PluginSeconds> plugin_seconds;
  int timing_sample_every = 1;  // phases were timed on 1 step in this many
  std::uint64_t total_steps = 0;
  double wall_seconds = 0;
  std::uint64_t ode_collide_calls = 0, contact_refreshes = 0;
  std::uint64_t contact_local_refreshes = 0, contact_requeried = 0;  // OdeContacts::local_refresh
  std::uint64_t contact_prunes = 0;                                   // OdeContacts::prune
  std::size_t contact_candidates = 0;
  std::size_t contact_blocks = 0, contact_groups = 0;  // OdeContacts' simple spaces of geoms, of blocks
  std::size_t contact_memory_bytes = 0;
  std::size_t elements = 0, bonds = 0;
  int threads = 1;            // threads the run used
  int threads_requested = 1;  // --threads (after the cap at the cores)
  double mass_scaling_time_step = 0;  // s, 0: none
  std::size_t mass_scaled_elements = 0;
  double mass_added_fraction = 0;     // added mass / physical mass
  std::map<std::string, std::size_t> bonds_per_family;
  std::vector<std::string> outputs;  // files written in the run folder
};

// the default of RunOptions::parallel_grain (bench/README.md, "Threads
// inside a run": where a second thread starts to pay): the SDK's
inline constexpr std::size_t kParallelGrain = kDefaultParallelGrain;

struct RunOptions {
  std::filesystem::path run_dir;  // must exist; experiment.xml, run.json go here
  std::FILE* progress = stdout;   // null: silent
  bool terminal = false;          // live progress line
  bool profile = false;           // time every step's phases (else 1 in 64)
  int threads = 1;                // threads inside the run (kernels, integrator)
  // Context::parallel_grain: a model of fewer than 2 x this elements runs
  // on one thread (0: every model and loop on `threads`, for the tests of
  // the threaded kernels); in a threaded run a loop's split is
  // Context::threads_for's
  std::size_t parallel_grain = kParallelGrain;
  std::string command_line;
  std::map<std::string, std::string> overrides;
  // start the first time step from this state file (state_file.h) instead
  // of the built positions (empty: none)
  std::filesystem::path initial_state;
  // write <run_dir>/state-<label>.bin at the end of each of these steps
  std::vector<std::string> save_state_after;
};

class Simulation {
 public:
  Simulation(Experiment& experiment, RunOptions options);
  ~Simulation();

  // Runs everything; never throws for a failed run (NaN, runaway, a plugin
  // error at run time): the record says "failed" and why, and everything
  // written so far stays. run.json is rewritten after each step.
  const RunRecord& run();

  Model& model() { return model_; }
  const RunRecord& record() const { return record_; }
  std::string profile_table() const;

 private:
  struct PhaseLists {
    std::vector<Plugin*> begin, pre, force, post, end;
    // per plugin of begin, pre, force, post, end: its row of plugin_seconds
    std::vector<std::size_t> begin_rows, pre_rows, force_rows, post_rows, end_rows;
    std::vector<Index> prescribed;
    double dt = 0;  // the step's (auto) time step before rounding to the duration
  };
  void run_build_step(std::size_t index);
  void run_time_step(std::size_t index);
  // fewer threads for a small model (RunOptions::parallel_grain),
  // once the model is built and before any plugin of a time step starts
  void settle_threads();
  // "file:line: <Element>: ", the start of the messages of its errors
  std::string where(const PluginInstance& instance) const;
  // a plugin's build or init, its errors named, and what it publishes
  // checked against its declare()
  template <class F>
  void start_plugin(const PluginInstance& instance, F&& start);
  PhaseLists prepare_step(const StepSpec& step);
  void run_dynamics(const StepSpec& step, const PhaseLists& lists, StepRecord& rec);
  void run_relaxation(const StepSpec& step, const PhaseLists& lists, StepRecord& rec);
  void run_newton(const StepSpec& step, const PhaseLists& lists, StepRecord& rec);
  // Scales what a time loop added to the sampled phase and plugin times so
  // that they sum to its wall time (when `on`: phases timed 1 step in N).
  class SampledTimes {
   public:
    SampledTimes(RunRecord& record, bool on);
    ~SampledTimes();
    SampledTimes(const SampledTimes&) = delete;
    SampledTimes& operator=(const SampledTimes&) = delete;

   private:
    using Clock = std::chrono::steady_clock;
    RunRecord& record_;
    bool on_;
    Clock::time_point start_;
    std::array<double, static_cast<int>(HostPhase::kCount)> phases_;
    std::vector<double> plugins_;
  };
  // Times the phases of one time step (or one relaxation / Newton force
  // evaluation) into record_.phase_seconds and the plugins into
  // record_.plugin_seconds, when `timed` (else does nothing); each lap is
  // weighted by `weight` (the sampling: 1 step timed in `weight`).
  class StepTimer {
   public:
    StepTimer(RunRecord& record, bool timed, double weight);
    void lap(HostPhase phase);
    // the plugins of one phase list, each on its own clock when timed
    template <class Method>
    void call(const std::vector<Plugin*>& list, const std::vector<std::size_t>& rows, Context& ctx, Method method);

   private:
    RunRecord& record_;
    bool timed_;
    double weight_;
    std::chrono::steady_clock::time_point mark_;
  };
  // one force evaluation as in a time step, without the integration, timed
  // by `timer` (the overload without one times every call: Newton's)
  // (`before_constraints`, if given, runs between the force and the
  // post_force phases)
  void evaluate_forces(const PhaseLists& lists, StepTimer& timer,
                       const std::function<void()>* before_constraints = nullptr);
  void evaluate_forces(const PhaseLists& lists);
  // relax, newton: the elements no constraint prescribes, in index order
  std::vector<Index> free_elements_of(const PhaseLists& lists) const;
  // relax, newton: every constraint's remaining move (velocity * ctx.dt) is
  // below 1e-9 of its element's radius
  bool constraints_placed(const PhaseLists& lists) const;
  // after a converged load level (relax, newton): velocities zeroed, sensors, progress
  void end_level(const PhaseLists& lists, int level);
  // after the last level: the step's time, step and iteration counts
  void end_static_step(const StepSpec& step, double t_start, std::uint64_t iterations, StepRecord& rec);
  std::vector<double> stiffness_per_element(const StepSpec& step) const;
  // Experiment force_paths: the net force on each listed set from each
  // force plugin alone (the plugins run again, one at a time, on the
  // current positions: a dynamic step's last evaluation, a static step's
  // converged level), appended to force_paths.csv with the step's `label`
  // and `time`; the forces are left as they were
  void write_force_paths(const std::string& label, const PhaseLists& lists, double time);
  void apply_mass_scaling(const StepSpec& step);
  void check_state(const StepSpec& step);
  void record_step_end(StepRecord& rec);
  void write_run_json();
  void finish_plugins(const std::vector<std::size_t>& which);

  Experiment& experiment_;
  RunOptions options_;
  Model model_;
  OdeContacts contacts_;
  Context context_;
  RunRecord record_;
  Progress progress_;
  bool mass_scaled_ = false;
  std::set<const Plugin*> warned_no_tangent_;  // the force plugins already warned of (no tangent)
};

// Writes run.json (nlohmann::json).
void write_run_json(const std::filesystem::path& file, const Experiment& experiment,
                    const RunOptions& options, const RunRecord& record);

}  // namespace myodem
