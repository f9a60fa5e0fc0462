// Helpers shared by the tests: a loaded registry, temporary folders, and
// running an experiment in-process.
#pragma once

#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "experiment.h"
#include "registry.h"
#include "simulation.h"

namespace myodem::test {

// The registry with the build's plugins, loaded once.
PluginRegistry& registry();

// A fresh empty folder under the build tree's test scratch area, removed
// when the object dies.
class TempDir {
 public:
  explicit TempDir(const std::string& hint = "t");
  ~TempDir();
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

// Writes `text` to `file` (creating folders).
void write_text(const std::filesystem::path& file, const std::string& text);
std::string read_text(const std::filesystem::path& file);

// A scenario file of xml_scenarios/.
std::filesystem::path scenario(const std::string& name);

// Loads `file` with `overrides` and runs it into `run_dir` (created),
// silently. The Simulation stays alive for inspection of the model.
struct Run {
  std::unique_ptr<Experiment> experiment;
  std::unique_ptr<Simulation> simulation;
  const RunRecord& record() const { return simulation->record(); }
  Model& model() { return simulation->model(); }
  // the final value of `quantity` at the end of step `label`
  double final(const std::string& label, const std::string& quantity) const;
  // the experiment's first instance of the plugin `name` (nullptr if none)
  PluginInstance* instance(const std::string& name) const;
};
Run run_experiment(const std::filesystem::path& file, const std::map<std::string, std::string>& overrides,
                   const std::filesystem::path& run_dir, int threads = 1);

// A sweep's table.csv: each row by the text of its first `key_columns`
// columns, joined by ',' ("-0.1", or "0.5,-0.1" for a family's table), the
// numbers by column name (the header's name without its unit), the status
// column as text.
struct SweepRow {
  std::map<std::string, double> value;
  std::string status;
};
std::map<std::string, SweepRow> read_sweep_table(const std::filesystem::path& file, std::size_t key_columns = 1);

// Runs the myodem executable with `args` (shell-quoted by the caller),
// returns the exit status; output goes to `output` if given; from the
// folder `cwd` if given (else the test's own).
int run_myodem(const std::string& args, std::string* output = nullptr, const std::filesystem::path& cwd = {});

}  // namespace myodem::test
