// Run folders: never silently overwritten.
#pragma once

#include <filesystem>
#include <string>

namespace myodem {

// The folder for a new run. With `explicit_dir` empty: a new folder
// <out_dir>/<name>-<YYYYmmdd-HHMMSS>[-N] that does not exist yet. With
// `explicit_dir`: that folder, which must not exist or be empty, unless
// `force` (then its old content is removed first). Creates it.
std::filesystem::path create_run_dir(const std::filesystem::path& out_dir, const std::string& name,
                                     const std::filesystem::path& explicit_dir, bool force);

}  // namespace myodem
