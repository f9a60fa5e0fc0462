#include "test_support.h"

#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <fstream>
#include <sstream>

namespace myodem::test {

namespace fs = std::filesystem;

PluginRegistry& registry() {
  static PluginRegistry* r = [] {
    auto* reg = new PluginRegistry;
    reg->load_default();
    return reg;
  }();
  return *r;
}

TempDir::TempDir(const std::string& hint) {
  static std::atomic<int> counter{0};
  const fs::path root = fs::path(MYODEM_TEST_BINARY_DIR) / "test_scratch";
  fs::create_directories(root);
  path_ = root / (hint + "-" + std::to_string(getpid()) + "-" + std::to_string(counter++));
  fs::remove_all(path_);
  fs::create_directories(path_);
}

TempDir::~TempDir() {
  std::error_code ec;
  if (!std::getenv("MYODEM_KEEP_TEST_FILES")) fs::remove_all(path_, ec);
}

void write_text(const fs::path& file, const std::string& text) {
  if (file.has_parent_path()) fs::create_directories(file.parent_path());
  std::ofstream out(file);
  out << text;
}

std::string read_text(const fs::path& file) {
  std::ifstream in(file);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

fs::path scenario(const std::string& name) { return fs::path(MYODEM_TEST_SOURCE_DIR) / "xml_scenarios" / name; }

double Run::final(const std::string& label, const std::string& quantity) const {
  for (const auto& s : record().steps)
    if (s.label == label) return s.quantities.at(quantity);
  throw Error("no step " + label);
}

PluginInstance* Run::instance(const std::string& name) const {
  for (const auto& inst : experiment->instances)
    if (inst->name() == name) return inst.get();
  return nullptr;
}

Run run_experiment(const fs::path& file, const std::map<std::string, std::string>& overrides, const fs::path& run_dir,
                   int threads) {
  Run run;
  run.experiment = load_experiment(file, overrides, registry());
  fs::create_directories(run_dir);
  RunOptions options;
  options.run_dir = run_dir;
  options.progress = nullptr;
  options.threads = threads;
  options.parallel_grain = 0;  // the tests of the threaded kernels use small models
  run.simulation = std::make_unique<Simulation>(*run.experiment, options);
  run.simulation->run();
  return run;
}

int run_myodem(const std::string& args, std::string* output, const fs::path& cwd) {
  const std::string command = (cwd.empty() ? std::string() : "cd '" + cwd.string() + "' && ") + "'" +
                              MYODEM_TEST_EXECUTABLE + "' " + args + " 2>&1";
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return -1;
  std::string text;
  char buffer[4096];
  while (std::size_t n = fread(buffer, 1, sizeof buffer, pipe)) text.append(buffer, n);
  const int status = pclose(pipe);
  if (output) *output = text;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::map<std::string, SweepRow> read_sweep_table(const fs::path& file, std::size_t key_columns) {
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);
  std::vector<std::string> names;
  {
    std::stringstream header(line);
    std::string cell;
    while (std::getline(header, cell, ',')) names.push_back(cell.substr(0, cell.find(' ')));
  }
  std::map<std::string, SweepRow> rows;
  while (std::getline(in, line)) {
    std::stringstream cells(line);
    std::string cell, key;
    SweepRow row;
    for (std::size_t c = 0; std::getline(cells, cell, ','); ++c) {
      if (c < key_columns) key += (c ? "," : "") + cell;
      else if (c < names.size() && names[c] == "status") row.status = cell;
      else if (c < names.size()) row.value[names[c]] = std::stod(cell);
    }
    rows[key] = row;
  }
  return rows;
}

}  // namespace myodem::test
