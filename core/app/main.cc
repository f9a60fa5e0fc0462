// The myodem command: parse argv (CLI11), call the host library.
#include <unistd.h>

#include <CLI/CLI.hpp>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <thread>

#include "cores.h"
#include "experiment.h"
#include "expression.h"
#include "interrupt.h"
#include "myodem/version.h"
#include "registry.h"
#include "run_output.h"
#include "schema.h"
#include "simulation.h"
#include "state_file.h"
#include "sweep.h"

namespace fs = std::filesystem;
using namespace myodem;

namespace {

// exit codes
constexpr int kOk = 0;
constexpr int kRunFailed = 1;
constexpr int kBadInput = 2;

std::map<std::string, std::string> parse_sets(const std::vector<std::string>& sets) {
  std::map<std::string, std::string> out;
  for (const auto& s : sets) {
    auto [name, value] = parse_assignment(s);
    const auto [it, added] = out.emplace(name, value);
    // the same parameter twice: which one was meant is not for us to guess
    if (!added && it->second != value)
      throw Error("--set " + name + " is given twice, as " + it->second + " and as " + value + ": give it once");
  }
  return out;
}

std::string joined_command_line(int argc, char** argv) {
  std::string out;
  for (int i = 0; i < argc; ++i) out += (i ? " " : "") + std::string(argv[i]);
  return out;
}

// `myodem check`: what the experiment would run, after --set and ${}
std::string experiment_summary(const Experiment& e) {
  std::string out = e.file.string() + ": valid; experiment '" + e.name + "', " + std::to_string(e.params.size()) +
                    " parameters, " + std::to_string(e.instances.size()) + " plugins, " +
                    std::to_string(e.steps.size()) + " steps; nothing was run or written\n";
  if (!e.params.empty()) {
    out += "parameters (* set on the command line):\n";
    std::size_t width = 4;
    for (const auto& p : e.params) width = std::max(width, p.name.size());
    const auto numbers = e.numeric_params();
    for (const auto& p : e.params) {
      std::string line = "  " + std::string(p.overridden ? "* " : "  ") + p.name;
      line.resize(width + 4, ' ');
      line += " = " + p.value;
      const auto it = numbers.find(p.name);
      // an expression: its value too
      if (it != numbers.end() && is_compound_number(p.value)) line += " = " + format_number(it->second);
      if (!p.unit.empty() && p.unit != "1") line += " " + p.unit;
      out += line + "\n";
    }
  }
  out += "steps:\n";
  for (std::size_t k = 0; k < e.steps.size(); ++k) {
    const StepSpec& st = e.steps[k];
    std::string line = "  " + st.label + " (line " + std::to_string(st.line) + "): ";
    if (!st.timed) {
      line += "build";
    } else {
      line += format_number(st.duration) + " s, " + st.solver;
      if (st.solver == "dynamic")
        line += st.auto_time_step ? ", automatic time step" : ", time step " + format_number(st.time_step) + " s";
      else
        line += ", " + std::to_string(st.load_levels) + " load levels to " + format_number(st.force_tolerance) + " N";
      if (st.damping > 0) line += ", damping " + format_number(st.damping) + " 1/s";
    }
    out += line + "\n";
  }
  out += "plugins, in document order, and the steps they take part in:\n";
  for (std::size_t i = 0; i < e.instances.size(); ++i) {
    std::string steps;
    for (const StepSpec& st : e.steps)
      if (std::find(st.active.begin(), st.active.end(), i) != st.active.end())
        steps += (steps.empty() ? "" : ", ") + st.label;
    out += "  " + e.instances[i]->label() + ": " + (steps.empty() ? std::string("no step") : steps) + "\n";
  }
  if (e.mass_scaling_time_step > 0)
    out += "mass scaling: masses raised so that the stable time step is at least " +
           format_number(e.mass_scaling_time_step) + " s\n";
  if (!e.force_paths.empty()) {
    std::string sets;
    for (const auto& set : e.force_paths) sets += (sets.empty() ? "" : ", ") + set;
    out += "force paths (force_paths.csv, at the end of each time step and load level): " + sets + "\n";
  }
  return out;
}

fs::path self_executable(const char* argv0) {
  std::error_code ec;
  fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::absolute(argv0) : exe;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"myodem " MYODEM_VERSION_STRING
               ": discrete element models of the active muscle-tendon complex.\n"
               "Experiments are XML files (see xml_scenarios/); plugins are shared objects\n"
               "found in the build's plugin folder, MYODEM_PLUGIN_PATH and <Experiment plugin_path=\"...\">."};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string(MYODEM_VERSION_STRING));

  // run
  auto* run = app.add_subcommand("run", "run one experiment");
  std::string run_file;
  std::vector<std::string> run_sets;
  std::string run_out;
  bool run_force = false, run_profile = false, run_quiet = false;
  int run_threads = 1;
  run->add_option("file", run_file, "experiment XML file")->required();
  run->add_option("--set", run_sets, "name=value: override a <Param> (repeatable)");
  run->add_option("--out", run_out, "run folder (default: a new folder in the experiment's out_dir)");
  run->add_flag("--force", run_force, "replace --out if it exists");
  run->add_flag("--profile", run_profile, "time every step's phases and print the table");
  run->add_flag("--quiet", run_quiet, "no progress display");
  run->add_option("--threads,-t", run_threads, "threads inside the run (default 1; results are deterministic for a given count)")
      ->check(CLI::Range(1, 256));
  std::size_t run_grain = myodem::kParallelGrain;
  run->add_option("--parallel-grain", run_grain,
                  "with --threads: a model of fewer than 2 x this many elements runs on one thread (default " +
                      std::to_string(myodem::kParallelGrain) + "; 0: every model on its threads)")
      ->check(CLI::NonNegativeNumber);
  std::string run_initial_state;
  std::vector<std::string> run_save_state;
  run->add_option("--initial-state", run_initial_state,
                  "start the first time step from this state file (written by --save-state for the same model) "
                  "instead of the built positions");
  run->add_option("--save-state", run_save_state,
                  "step label: write state-<label>.bin in the run folder at the end of that step (repeatable)");

  // sweep
  auto* sweep = app.add_subcommand("sweep", "run one experiment for many values of a parameter, in parallel");
  std::string sweep_file, sweep_vary, sweep_out;
  std::vector<std::string> sweep_sets;
  int sweep_jobs = 0, sweep_threads = 1;
  bool sweep_force = false, sweep_table_only = false;
  sweep->add_option("file", sweep_file, "experiment XML file")->required();
  sweep->add_option("--vary", sweep_vary, "name=from:to:step or name=v1,v2,...")->required();
  sweep->add_option("--set", sweep_sets, "name=value for every point (repeatable)");
  sweep->add_option("--out", sweep_out, "sweep folder (default: <out_dir>/<name>-sweep-<name>); resumed if it exists");
  sweep->add_option("--jobs,-j", sweep_jobs, "points run at once (default: the number of cores / --threads)")
      ->check(CLI::Range(1, 1024));
  sweep->add_option("--threads,-t", sweep_threads,
                    "threads inside each point's run (myodem run --threads; default 1): for a continued curve, "
                    "whose points wait for each other, or a model too big for one core's cache")
      ->check(CLI::Range(1, 1024));
  sweep->add_flag("--force", sweep_force, "discard the folder's earlier points and start again");
  sweep->add_flag("--table-only", sweep_table_only, "only rebuild table.csv and the plots from the points there");
  std::string sweep_continuation, sweep_by;
  sweep->add_option("--by", sweep_by,
                    "name=v1,v2,... (or from:to:step): a family of curves, one sweep of --vary per value of this "
                    "parameter, in OUT/name=v; then OUT/table.csv with every curve and one plot per column with a "
                    "line per curve");
  sweep->add_option("--continuation", sweep_continuation,
                    "step label (e.g. stretch): start each point from the state its neighbour nearer the value of "
                    "smallest magnitude reached at the end of that step (a curve continued along its passive branch)");

  // check
  auto* check = app.add_subcommand("check", "validate an experiment file and say what it would run; runs and writes nothing");
  std::string check_file;
  std::vector<std::string> check_sets;
  bool check_xml = false;
  check->add_option("file", check_file, "experiment XML file")->required();
  check->add_option("--set", check_sets, "name=value: override a <Param> (repeatable)");
  check->add_flag("--xml", check_xml, "print the experiment as it would run (after ${} substitution), not the summary");

  auto* plugins = app.add_subcommand("plugins", "list the plugins found, one line each");
  auto* describe = app.add_subcommand("describe", "print a plugin's parameters (type, unit, default, doc), or an element's of the file (Experiment, Step, ...)");
  std::string describe_name;
  describe->add_option("name", describe_name, "plugin name")->required();
  auto* schema = app.add_subcommand("schema", "write the XSD of experiment files for all plugins found");
  std::string schema_out;
  schema->add_option("--out,-o", schema_out, "file (default: standard output)");

  try {
    app.parse(argc, argv);
  } catch (const CLI::RequiredError& e) {
    // `myodem foo`: CLI11 says only that a subcommand is required
    std::vector<std::string> names;
    for (const auto* sub : app.get_subcommands({})) names.push_back(sub->get_name());
    if (argc > 1 && argv[1][0] != '-' && std::find(names.begin(), names.end(), argv[1]) == names.end()) {
      std::string list;
      for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
      std::fprintf(stderr, "myodem: unknown command '%s' (the commands: %s; myodem --help)\n", argv[1], list.c_str());
      return kBadInput;
    }
    return app.exit(e) == 0 ? kOk : kBadInput;
  } catch (const CLI::ParseError& e) {
    // CLI11 prints the message (or the help); a usage error is bad input,
    // exit 2 as documented, not CLI11's own codes
    return app.exit(e) == 0 ? kOk : kBadInput;
  }

  // line by line into a log file too (a sweep's point logs), so that what
  // is written to stdout and stderr keeps its order there
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  install_stop_handlers();
  PluginRegistry registry;
  try {
    registry.load_default();
  } catch (const Error& e) {
    std::fprintf(stderr, "myodem: %s\n", e.what());
    return kBadInput;
  }

  try {
    if (*plugins) {
      std::size_t width = 4;
      for (const auto& d : registry.all()) width = std::max(width, d.name.size());
      auto sorted = registry.all();
      std::sort(sorted.begin(), sorted.end(), [](const auto& a, const auto& b) { return a.name < b.name; });
      for (const auto& d : sorted)
        std::printf("%-*s  %s\n", static_cast<int>(width), d.name.c_str(), d.summary.c_str());
      if (sorted.empty()) std::printf("no plugins found (search path: build folder, installed folder, MYODEM_PLUGIN_PATH)\n");
      return kOk;
    }
    if (*describe) {
      const PluginDescriptor* d = registry.find(describe_name);
      if (!d) {
        for (const HostElement& e : host_elements())
          if (e.name == describe_name) {
            std::fputs(describe_host_element(e).c_str(), stdout);
            return kOk;
          }
        std::vector<std::string> names = registry.names();
        for (const HostElement& e : host_elements()) names.push_back(e.name);
        std::fprintf(stderr, "myodem: no plugin or element '%s'%s; `myodem plugins` lists the plugins, and "
                     "Experiment, Param, Step, SweepTable, Column and SweepPlot are the file's own elements (a "
                     "plugin of your own: put its folder or library in MYODEM_PLUGIN_PATH; <Experiment "
                     "plugin_path> loads it for that file only)\n",
                     describe_name.c_str(), did_you_mean(describe_name, names).c_str());
        return kBadInput;
      }
      std::fputs(describe_plugin(*d, quantities_with_defaults(*d, registry)).c_str(), stdout);
      return kOk;
    }
    if (*schema) {
      const std::string xsd = experiment_schema(registry);
      if (schema_out.empty()) std::fputs(xsd.c_str(), stdout);
      else {
        std::ofstream out(schema_out);
        out << xsd;
        if (!out) throw Error(schema_out + ": cannot write");
        std::printf("wrote %s\n", schema_out.c_str());
      }
      return kOk;
    }
    if (*check) {
      const auto experiment = load_experiment(check_file, parse_sets(check_sets), registry);
      if (check_xml) {
        std::fputs(experiment->document_as_run.c_str(), stdout);
      } else {
        std::fputs(experiment_summary(*experiment).c_str(), stdout);
      }
      return kOk;
    }
    if (*sweep) {
      SweepOptions o;
      o.experiment_file = sweep_file;
      parse_vary(sweep_vary, o.variable, o.values);
      o.overrides = parse_sets(sweep_sets);
      if (o.overrides.count(o.variable)) throw Error("--set " + o.variable + " conflicts with --vary " + o.variable);
      {
        // the swept name must be a parameter, said as --vary's (the sweep
        // would otherwise refuse it as a --set of its first value); read at
        // the first value, as the sweep reads it
        auto first = o.overrides;
        first[o.variable] = format_number(o.values.front());
        load_experiment(o.experiment_file, first, registry, {{o.variable, "--vary " + sweep_vary}});
      }
      o.out = sweep_out;
      o.jobs = sweep_jobs;
      o.threads = sweep_threads;
      {
        // more threads than cores only makes them wait for each other
        const int cores = usable_cores();
        const int jobs = myodem::sweep_jobs(o);
        if (static_cast<long long>(jobs) * sweep_threads > cores)
          std::fprintf(stderr,
                       "myodem: -j %d x --threads %d = %lld threads on %d core%s (the machine's, or this process's "
                       "affinity): they will wait for each other\n",
                       jobs, sweep_threads, static_cast<long long>(jobs) * sweep_threads, cores,
                       cores == 1 ? "" : "s");
      }
      o.force = sweep_force;
      o.self_executable = self_executable(argv[0]);
      o.terminal = isatty(STDOUT_FILENO);
      o.continuation = sweep_continuation;
      SweepResult r;
      if (!sweep_by.empty()) {
        std::string by;
        std::vector<double> by_values;
        parse_vary(sweep_by, by, by_values, "--by");
        r = run_sweep_family(o, by, by_values, registry, sweep_table_only);
      } else {
        r = sweep_table_only ? tabulate_sweep(o, registry) : run_sweep(o, registry);
      }
      const int sig = stop_signal();
      std::printf("points: %d, completed: %d, %s: %d\n", r.points, r.completed,
                  sig ? "interrupted, failed or not run" : "failed", r.points - r.completed);
      std::printf("table: %s\n", r.table.string().c_str());
      for (const auto& p : r.plots) std::printf("plot:  %s\n", p.string().c_str());
      if (sig) {
        std::fprintf(stderr, "myodem: sweep interrupted by %s: the points not completed run again when the same "
                     "command is given again\n", signal_description(sig));
        return 128 + sig;
      }
      return r.completed == r.points ? kOk : kRunFailed;
    }
    // run
    auto experiment = load_experiment(run_file, parse_sets(run_sets), registry);
    // the state options are checked before the run folder is made
    for (const auto& label : run_save_state)
      if (!experiment->step(label)) throw Error("--save-state " + label + ": " + experiment->no_step_message(label));
    if (!run_initial_state.empty()) {
      const auto& steps = experiment->steps;
      if (std::none_of(steps.begin(), steps.end(), [](const StepSpec& st) { return st.timed; }))
        throw Error("--initial-state: " + run_file + " has no time step to start from it");
      std::error_code ec;
      if (fs::is_directory(run_initial_state, ec))
        throw Error("--initial-state " + run_initial_state +
                    ": a folder, not a state file (a run folder holds state-<step>.bin, written with --save-state)");
      if (!fs::is_regular_file(run_initial_state, ec))
        throw Error("--initial-state " + run_initial_state + ": no such file");
      check_state_file_header(run_initial_state);
    }
    const fs::path dir = create_run_dir(experiment->out_dir, experiment->name, run_out, run_force, run_file);
    RunOptions options;
    options.run_dir = dir;
    options.terminal = isatty(STDOUT_FILENO);
    options.progress = run_quiet ? nullptr : stdout;
    options.profile = run_profile;
    // more threads than cores only makes them wait for each other
    const int cores = usable_cores();
    if (run_threads > cores) {
      std::fprintf(stderr, "myodem: --threads %d: this process may use %d core%s (the machine's, or its affinity: taskset, a job's cpuset); using %d\n", run_threads, cores, cores == 1 ? "" : "s", cores);
      run_threads = cores;
    }
    options.threads = run_threads;
    options.parallel_grain = run_grain;
    options.command_line = joined_command_line(argc, argv);
    options.overrides = parse_sets(run_sets);
    options.initial_state = run_initial_state;
    options.save_state_after = run_save_state;
    std::printf("run folder: %s\n", dir.string().c_str());
    Simulation simulation(*experiment, options);
    const RunRecord& record = simulation.run();
    if (run_profile) std::fputs(simulation.profile_table().c_str(), stdout);
    if (record.status == "interrupted") {
      std::fprintf(stderr, "myodem: %s\nwhat was written so far is kept in %s (see run.json)\n", record.message.c_str(),
                   dir.string().c_str());
      return 128 + record.signal;
    }
    if (record.status != "completed") {
      std::fprintf(stderr, "myodem: run failed: %s\nwhat was written so far is kept in %s (see run.json)\n",
                   record.message.c_str(), dir.string().c_str());
      return kRunFailed;
    }
    std::printf("completed in %.3g s; results in %s\n", record.wall_seconds, dir.string().c_str());
    return kOk;
  } catch (const Error& e) {
    std::fprintf(stderr, "myodem: %s\n", e.what());
    return kBadInput;
  } catch (const std::exception& e) {
    // not one of ours: a bug, or a file of another shape than expected;
    // reported, not an abort
    std::fprintf(stderr, "myodem: internal error: %s\n", e.what());
    return kRunFailed;
  }
}
