#include "model/base/input_file.h"

#include <filesystem>

#include "model/base/error.h"

namespace endoguide {

namespace fs = std::filesystem;

void checkInputFile(const std::string& path) {
  std::error_code ec;
  const fs::file_status s = fs::status(path, ec);
  if (ec || !fs::exists(s)) throw inputError(path, 0, "file not found");
  if (fs::is_directory(s)) throw inputError(path, 0, "a folder, not a file");
  if (!fs::is_regular_file(s))
    throw inputError(path, 0, "not a regular file (a FIFO, socket or device)");
}

bool isRegularFile(const std::string& path) {
  std::error_code ec;
  return fs::is_regular_file(path, ec);
}

}  // namespace endoguide
