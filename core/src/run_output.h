// Run folders: never silently overwritten.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace myodem {

// The folder for a new run. With `explicit_dir` empty: a new folder
// <out_dir>/<name>-<YYYYmmdd-HHMMSS>[-N] that does not exist yet. With
// `explicit_dir`: that folder, which must not exist or be empty, unless
// `force` and it is a run folder (check_force_replaceable with run.json;
// then its old content is removed first). Creates it.
// `experiment_file`: the file being run (never deleted).
std::filesystem::path create_run_dir(const std::filesystem::path& out_dir, const std::string& name,
                                     const std::filesystem::path& explicit_dir, bool force,
                                     const std::filesystem::path& experiment_file = {});

// What --force may empty: throws (nothing touched) when `dir` is the current
// folder or holds it, holds `keep` (the experiment file being run), or holds
// none of `markers` at its top (then it is no myodem `what`, e.g. "run
// folder", and may hold anybody's files).
void check_force_replaceable(const std::filesystem::path& dir, const std::vector<std::string>& markers,
                             const std::string& what, const std::filesystem::path& keep);

}  // namespace myodem
