// run.json and run folders.
#include "run_output.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <ctime>
#include <fstream>

#include "expression.h"
#include "myodem/version.h"
#include "simulation.h"

namespace myodem {

namespace fs = std::filesystem;

namespace {
// `inner` is `outer` or inside it (both made absolute and normal; symlinks
// resolved where they exist)
bool is_within(const fs::path& inner, const fs::path& outer) {
  std::error_code ec;
  const fs::path a = fs::weakly_canonical(fs::absolute(inner, ec), ec);
  const fs::path b = fs::weakly_canonical(fs::absolute(outer, ec), ec);
  auto ai = a.begin();
  for (auto bi = b.begin(); bi != b.end(); ++bi, ++ai) {
    if (bi->empty()) continue;  // a trailing separator
    if (ai == a.end() || *ai != *bi) return false;
  }
  return true;
}
}  // namespace

void check_force_replaceable(const fs::path& dir, const std::vector<std::string>& markers, const std::string& what,
                             const fs::path& keep) {
  std::error_code ec;
  if (is_within(fs::current_path(ec), dir))
    throw Error(dir.string() + ": is the current folder or holds it; --force does not empty it (nothing was touched)");
  if (!keep.empty() && is_within(keep, dir))
    throw Error(dir.string() + ": holds the experiment file " + keep.string() +
                "; --force would delete it (nothing was touched; choose another --out)");
  for (const std::string& m : markers)
    if (fs::exists(dir / m, ec)) return;
  std::string list;
  for (const std::string& m : markers) list += (list.empty() ? "" : " or ") + m;
  throw Error(dir.string() + ": is not a " + what + " (no " + list + "); --force replaces only a " + what +
              ", so nothing was touched (choose another --out)");
}

fs::path create_run_dir(const fs::path& out_dir, const std::string& name, const fs::path& explicit_dir, bool force,
                        const fs::path& experiment_file) {
  std::error_code ec;
  if (!explicit_dir.empty()) {
    if (fs::exists(explicit_dir, ec)) {
      if (!fs::is_directory(explicit_dir, ec))
        throw Error(explicit_dir.string() + ": exists and is not a folder");
      if (!fs::is_empty(explicit_dir, ec)) {
        if (!force)
          throw Error(explicit_dir.string() + ": folder exists and is not empty; nothing was overwritten "
                      "(use --force to replace it, or choose another --out)");
        check_force_replaceable(explicit_dir, {"run.json"}, "run folder", experiment_file);
        fs::remove_all(explicit_dir, ec);
        if (ec) throw Error(explicit_dir.string() + ": cannot remove: " + ec.message());
      }
    }
    fs::create_directories(explicit_dir, ec);
    if (ec) throw Error(explicit_dir.string() + ": cannot create folder: " + ec.message());
    return explicit_dir;
  }
  char stamp[32];
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  localtime_r(&now, &tm);
  std::strftime(stamp, sizeof stamp, "%Y%m%d-%H%M%S", &tm);
  const fs::path base = out_dir / (name + "-" + stamp);
  for (int n = 1; n < 10000; ++n) {
    fs::path candidate = n == 1 ? base : fs::path(base.string() + "-" + std::to_string(n));
    fs::create_directories(out_dir, ec);
    if (ec) throw Error(out_dir.string() + ": cannot create folder: " + ec.message());
    // create_directory is atomic: false if it already existed
    if (fs::create_directory(candidate, ec)) return candidate;
    if (ec) throw Error(candidate.string() + ": cannot create folder: " + ec.message());
  }
  throw Error(out_dir.string() + ": cannot find a free run folder name");
}

namespace {
nlohmann::json number(double v) {
  if (std::isfinite(v)) return v;
  return std::isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf");
}
}  // namespace

void write_run_json(const fs::path& file, const Experiment& experiment, const RunOptions& options,
                    const RunRecord& record) {
  nlohmann::ordered_json j;
  j["myodem_version"] = kVersion;
  j["sdk_abi_version"] = kSdkAbiVersion;
  j["experiment"] = experiment.name;
  j["experiment_file"] = experiment.file.string();
  j["command_line"] = options.command_line;
  j["status"] = record.status;
  if (!record.message.empty()) j["message"] = record.message;
  const bool failed = record.status == "failed";
  if (failed || record.status == "interrupted") {
    // where the run stopped
    nlohmann::ordered_json where = {{"step", record.failed_step},
                                    {"time_step", record.failed_at_step},
                                    {"time", number(record.failed_at_time)}};
    if (failed) where["element"] = record.failed_element;
    else where["signal"] = record.signal;
    where["note"] = std::string("everything written before the ") + (failed ? "failure" : "signal") +
                    " is kept in this folder";
    j[failed ? "failure" : "interruption"] = where;
  }
  auto& params = j["parameters"];
  params = nlohmann::ordered_json::object();
  for (const auto& p : experiment.params)
    params[p.name] = {{"value", p.value}, {"unit", p.unit}, {"set_on_command_line", p.overridden}};
  // where each plugin of the experiment came from (a built-in's library or one's own)
  auto& libraries = j["plugin_libraries"];
  libraries = nlohmann::ordered_json::object();
  std::map<std::string, std::string> by_name;
  for (const auto& instance : experiment.instances)
    by_name[instance->name()] = fs::absolute(instance->descriptor->library).lexically_normal().string();
  for (const auto& [name, library] : by_name) libraries[name] = library;
  j["threads"] = record.threads;
  if (record.threads_requested != record.threads) j["threads_requested"] = record.threads_requested;
  if (!options.initial_state.empty()) j["initial_state"] = fs::absolute(options.initial_state).lexically_normal().string();
  if (!options.save_state_after.empty()) j["save_state_after"] = options.save_state_after;
  if (record.mass_scaling_time_step > 0)
    j["mass_scaling"] = {{"time_step_s", record.mass_scaling_time_step},
                         {"elements_scaled", record.mass_scaled_elements},
                         {"added_mass_fraction", number(record.mass_added_fraction)}};
  j["model"] = {{"elements", record.elements}, {"bonds", record.bonds}};
  for (const auto& [family, count] : record.bonds_per_family) j["model"]["bonds_per_family"][family] = count;
  auto& units = j["quantity_units"];
  units = nlohmann::ordered_json::object();
  for (const auto& [name, unit] : record.quantity_units) units[name] = unit;
  auto& steps = j["steps"];
  steps = nlohmann::ordered_json::array();
  for (const auto& s : record.steps) {
    nlohmann::ordered_json st;
    st["label"] = s.label;
    st["kind"] = s.timed ? "time" : "build";
    st["start_time_s"] = number(s.start_time);
    st["end_time_s"] = number(s.end_time);
    if (s.timed) {
      st["time_steps"] = s.steps;
      st["time_step_s"] = number(s.time_step);
      st["time_step_auto"] = s.auto_time_step;
      st["solver"] = s.solver;
      if (s.solver == "relax") st["relaxation_iterations"] = s.iterations;
      if (s.solver == "newton") {
        st["newton_iterations"] = s.iterations;
        st["force_evaluations"] = s.force_evaluations;
        st["factorizations"] = s.factorizations;
        st["linear_solver_seconds"] = number(s.solver_seconds);
      }
    }
    st["wall_seconds"] = number(s.wall_seconds);
    for (const auto& [name, value] : s.quantities) st["final"][name] = number(value);
    steps.push_back(st);
  }
  auto& phases = j["timings"];
  phases["wall_seconds"] = number(record.wall_seconds);
  phases["total_time_steps"] = record.total_steps;
  phases["timed_one_step_in"] = record.timing_sample_every;
  for (int p = 0; p < static_cast<int>(HostPhase::kCount); ++p)
    phases["phase_seconds"][host_phase_name(static_cast<HostPhase>(p))] = number(record.phase_seconds[p]);
  phases["plugin_seconds"] = nlohmann::ordered_json::array();
  for (const auto& row : record.plugin_seconds)
    phases["plugin_seconds"].push_back(
        {{"phase", host_phase_name(row.phase)}, {"plugin", row.plugin}, {"seconds", number(row.seconds)}});
  j["contacts"] = {{"ode_collide_calls", record.ode_collide_calls},
                   {"refreshes", record.contact_refreshes},
                   {"local_refreshes", record.contact_local_refreshes},
                   {"requeried_elements", record.contact_requeried},
                   {"prunes", record.contact_prunes},
                   {"candidates", record.contact_candidates},
                   {"blocks", record.contact_blocks},
                   {"groups", record.contact_groups},
                   {"memory_bytes", record.contact_memory_bytes}};
  j["outputs"] = record.outputs;
  // write to a temporary file, then rename: a crash never leaves half a file
  const fs::path tmp = file.string() + ".tmp";
  {
    std::ofstream out(tmp);
    out << j.dump(2) << '\n';
    if (!out) throw Error(file.string() + ": cannot write");
  }
  fs::rename(tmp, file);
}

}  // namespace myodem
