#include "model/base/atomic_file.h"

#include <unistd.h>

#include <fstream>
#include <system_error>

#include "model/base/error.h"

namespace endoguide {

void writeAtomically(const std::filesystem::path& path,
                     const std::function<void(const std::filesystem::path&)>& write) {
  namespace fs = std::filesystem;
  const fs::path parent = path.has_parent_path() ? path.parent_path() : fs::path(".");
  if (!fs::is_directory(parent))
    throw inputError(path.string(), 0, "output directory does not exist");
  // The extension stays last so writers that pick a format by suffix still can.
  const fs::path tmp = parent / ("." + path.stem().string() + ".tmp" + std::to_string(getpid()) +
                                 path.extension().string());
  try {
    write(tmp);
    if (!fs::exists(tmp)) throw std::runtime_error(path.string() + ": writer produced no file");
    fs::rename(tmp, path);
  } catch (...) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw;
  }
}

void writeTextAtomically(const std::filesystem::path& path, const std::string& text) {
  writeAtomically(path, [&](const std::filesystem::path& tmp) {
    std::ofstream out(tmp, std::ios::binary);
    out << text;
    out.close();
    if (!out) throw inputError(path.string(), 0, "cannot write file");
  });
}

}  // namespace endoguide
