// ForceSensor: samples named quantities every N steps (and at the last step
// of each Step) into a CSV file of the run folder, one flushed row at a time.
#include <cerrno>
#include <cinttypes>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <system_error>
#include <vector>

#include "myodem/plugin.h"

namespace {

using myodem::Context;
using myodem::Params;

struct ForceSensorConfig {
  std::filesystem::path file = "force.csv";  // relative to the run folder
  long long every = 100;                     // steps
  std::vector<std::string> quantities;
};

// a CSV field, quoted when it holds a separator, a quote or a line break
std::string csv_field(const std::string& text) {
  if (text.find_first_of(",\"\n\r") == std::string::npos) return text;
  std::string quoted = "\"";
  for (char c : text) {
    if (c == '"') quoted += '"';
    quoted += c;
  }
  return quoted + "\"";
}

struct FileCloser {
  void operator()(std::FILE* f) const {
    if (f) std::fclose(f);
  }
};

class ForceSensor final : public myodem::Plugin {
 public:
  explicit ForceSensor(const Params& p) {
    config_.file = std::filesystem::path(p.run_relative_path("file"));
    config_.every = p.integer("every");
    if (config_.every < 1)
      throw myodem::ParamError(
          "every", "must be >= 1, got " + std::to_string(config_.every));
    config_.quantities = p.list("quantities");
    if (config_.quantities.empty())
      throw myodem::ParamError("quantities",
                               "must name at least one quantity");
  }

  void declare(myodem::Declarations& d) const override { d.writes(config_.file.string()); }

  void init(Context& ctx) override {
    // resolve the quantities once
    const myodem::Model& model = ctx.model;
    columns_.clear();
    for (const std::string& name : config_.quantities) {
      if (!model.has_quantity(name))
        throw myodem::Error(
            "no published quantity '" + name + "'" +
            myodem::did_you_mean(name, model.quantity_names()));
      const myodem::Quantity& q = model.quantity(name);
      columns_.push_back({q.name, q.unit, q.value});
    }

    // open a new file: never overwrite one
    path_ = ctx.run_dir / config_.file;
    if (config_.file.has_parent_path()) {
      std::error_code ec;
      std::filesystem::create_directories(path_.parent_path(), ec);
      if (ec)
        throw myodem::Error("cannot create folder '" +
                            path_.parent_path().string() + "': " + ec.message());
    }
    if (std::filesystem::exists(path_))
      throw myodem::Error("'" + path_.string() +
                          "' already exists (output is never overwritten)");
    file_.reset(std::fopen(path_.c_str(), "wx"));
    if (!file_)
      throw myodem::Error("cannot create '" + path_.string() +
                          "': " + std::strerror(errno));

    // header: time, step, step label, then one column per quantity
    std::string header = "time [s],step,step_label";
    for (const Column& c : columns_)
      header += "," + csv_field(c.unit.empty() ? c.name
                                               : c.name + " [" + c.unit + "]");
    header += "\n";
    std::fputs(header.c_str(), file_.get());
    flush();
  }

  void end_of_step(Context& ctx) override {
    const bool periodic = ctx.step % static_cast<std::uint64_t>(config_.every) == 0;
    const bool last_of_step =
        ctx.time + 0.5 * ctx.dt >= ctx.step_start + ctx.step_duration;
    // a relaxation step calls this once per converged load level
    if (periodic || last_of_step || ctx.relaxing) write_row(ctx);
  }

  void finish(Context&) override {
    if (!file_) return;
    flush();
    file_.reset();
  }

 private:
  struct Column {
    std::string name;
    std::string unit;
    std::function<double()> value;
  };

  void write_row(const Context& ctx) {
    std::FILE* f = file_.get();
    if (!f) return;
    std::fprintf(f, "%.17g,%" PRIu64 ",%s", ctx.time, ctx.step,
                 csv_field(ctx.step_label).c_str());
    // + 0.0: a negative zero (a reaction of nothing) is written 0, not -0
    for (const Column& c : columns_) std::fprintf(f, ",%.17g", c.value() + 0.0);
    std::fputc('\n', f);
    flush();
  }

  void flush() {
    if (std::fflush(file_.get()) != 0 || std::ferror(file_.get()))
      throw myodem::Error("writing '" + path_.string() +
                          "' failed: " + std::strerror(errno));
  }

  ForceSensorConfig config_;
  std::vector<Column> columns_;
  std::filesystem::path path_;
  std::unique_ptr<std::FILE, FileCloser> file_;
};

myodem::PluginDescriptor descriptor() {
  myodem::PluginDescriptor d;
  d.name = "ForceSensor";
  d.summary = "samples named quantities into a CSV file of the run folder";
  d.doc =
      "Writes one CSV row every `every` steps and at the last step of each "
      "Step: the time, the step number, the Step's label, then the value of "
      "each quantity listed (e.g. hold.reaction, alpha, quasi_static). The "
      "header names each column with its unit. Numbers are written with 17 "
      "significant digits and every row is flushed, so a crash loses nothing "
      "and runs compare byte for byte. The file is created in the run folder "
      "and is never overwritten.";
  d.phases = myodem::phases_of<ForceSensor>();
  d.params = {
      myodem::path_param("file", "force.csv",
                         "CSV file, relative to the run folder"),
      myodem::int_param("every", "100", "sampling period in steps (>= 1)"),
      myodem::quantity_list_param("quantities", "hold.reaction",
                                  "comma-separated names of the quantities "
                                  "to record"),
  };
  d.create = [](const Params& p) { return std::make_unique<ForceSensor>(p); };
  return d;
}

}  // namespace

MYODEM_PLUGIN_LIBRARY(forcesensor) { registry.add(descriptor()); }
