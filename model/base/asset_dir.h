#pragma once
// endoguide's own data (endoscope specs, anatomies, scenarios: assets/ in the
// source tree) as the running binary finds it: never through the source
// tree's path, so a build or an installation can move.
#include <filesystem>
#include <string>
#include <vector>

namespace endoguide {

// The assets folder: $ENDOGUIDE_ASSETS if set, else the first
// share/endoguide/assets found beside the executable or one or two folders
// above it (`cmake --install` puts the binary in <prefix>/bin and the assets
// in <prefix>/share/endoguide/assets; the build tree mirrors that, so its
// tests and benchmarks in sub-folders find them too). std::runtime_error
// naming the places tried if there is none (a broken installation, exit 1).
const std::filesystem::path& assetDir();

// Where an installation keeps `relative` (a path below <prefix>): beside the
// executable's folder and one or two folders above it, nearest first. The
// assets and the lazily loaded modules (model/base/lazy_module.h) are found
// this way. std::runtime_error if /proc/self/exe cannot be read.
std::vector<std::filesystem::path> installedCandidates(const std::filesystem::path& relative);

// assetDir() / relative, as a string ("endoscopes/olympus-gif-100.json").
std::string assetPath(const std::string& relative);

}  // namespace endoguide
