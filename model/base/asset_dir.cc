#include "model/base/asset_dir.h"

#include <cstdlib>
#include <stdexcept>
#include <system_error>

namespace endoguide {

namespace fs = std::filesystem;

namespace {

fs::path findAssetDir() {
  if (const char* env = std::getenv("ENDOGUIDE_ASSETS"); env && *env) {
    if (!fs::is_directory(env))
      throw std::runtime_error(std::string("ENDOGUIDE_ASSETS=") + env + ": not a directory");
    return fs::path(env);
  }
  std::error_code ec;
  std::string tried;
  for (const fs::path& candidate :
       installedCandidates(fs::path("share") / "endoguide" / "assets")) {
    if (fs::is_directory(candidate, ec)) return candidate;
    tried += (tried.empty() ? "" : ", ") + candidate.string();
  }
  throw std::runtime_error("endoguide's assets are not installed (looked in " + tried +
                           "; set ENDOGUIDE_ASSETS or run cmake --install)");
}

}  // namespace

std::vector<fs::path> installedCandidates(const fs::path& relative) {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec)
    throw std::runtime_error("cannot locate the executable (/proc/self/exe): " + ec.message());
  std::vector<fs::path> candidates;
  fs::path dir = exe.parent_path();
  for (int up = 0; up < 3; ++up, dir = dir.parent_path()) candidates.push_back(dir / relative);
  return candidates;
}

const fs::path& assetDir() {
  static const fs::path dir = findAssetDir();
  return dir;
}

std::string assetPath(const std::string& relative) {
  return (assetDir() / relative).string();
}

}  // namespace endoguide
