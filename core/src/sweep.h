// `myodem sweep`: many independent runs of one experiment (one per value of
// a parameter), in parallel on the local cores, resumable, then one table
// and the plots the experiment's <SweepTable>/<SweepPlot> describe.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "registry.h"

namespace myodem {

struct SweepOptions {
  std::filesystem::path experiment_file;
  std::string variable;
  std::vector<double> values;
  std::map<std::string, std::string> overrides;  // --set, for every point
  std::filesystem::path out;                     // sweep folder; empty: default
  int jobs = 0;                                  // 0: the cores / threads (at least 1)
  int threads = 1;                               // threads inside each point's run (myodem run --threads)
  bool force = false;                            // start again from nothing
  std::filesystem::path self_executable;         // the myodem binary
  bool terminal = false;
  // step label (empty: none): each point starts from the state of its
  // neighbour nearer the anchor (the value of smallest magnitude) at the end
  // of that step, instead of from the built model: a force/length curve
  // continued along its passive branch. The anchor starts from the built
  // model; a point starts as soon as its neighbour has finished that step.
  std::string continuation;
};

// "strain=-0.7:0.7:0.01" (from:to:step, both ends included) or
// "alpha=0.25,0.5,1". Throws Error, naming `option`.
void parse_vary(const std::string& text, std::string& variable, std::vector<double>& values,
                const std::string& option = "--vary");

struct SweepResult {
  std::filesystem::path folder, table, plots_dir;
  std::vector<std::filesystem::path> plots;
  int points = 0, completed = 0, failed = 0, skipped = 0;
};

// Points run at once: -j, or as many as the cores hold with each point's
// --threads (at least 1).
int sweep_jobs(const SweepOptions& options);

SweepResult run_sweep(const SweepOptions& options, PluginRegistry& registry);

// Builds table.csv and the plots from the point folders already there.
SweepResult tabulate_sweep(const SweepOptions& options, PluginRegistry& registry);

// `myodem sweep --by NAME=v1,v2,...`: a family of curves, one ordinary
// sweep of `options` per value of the parameter NAME, each in its own
// folder OUT/NAME=v (resumable as any sweep), their points run together
// (a curve's before the next one's, a point that waits for its neighbour's
// state letting the next curve's start);
// then OUT/table.csv with every curve's rows (NAME first) and, for each
// column of each <SweepPlot>, OUT/<plot stem>_<column>.png with one line
// per curve. OUT/family.json records the family; another family's folder,
// or a plain sweep's, is refused untouched. With table_only, only the
// tables and plots are made again.
SweepResult run_sweep_family(const SweepOptions& options, const std::string& by, const std::vector<double>& by_values,
                             PluginRegistry& registry, bool table_only);

}  // namespace myodem
