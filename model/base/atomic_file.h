#pragma once
// Results are written atomically: into a temporary file beside the target,
// renamed over it only once complete, so a failed or killed run leaves no
// half-written output.
#include <filesystem>
#include <functional>
#include <string>

namespace endoguide {

// Calls write(tmpPath), then renames tmpPath to path. On any exception the
// temporary file is removed and the exception passes on.
void writeAtomically(const std::filesystem::path& path,
                     const std::function<void(const std::filesystem::path& tmpPath)>& write);

// Writes text to path atomically.
void writeTextAtomically(const std::filesystem::path& path, const std::string& text);

}  // namespace endoguide
