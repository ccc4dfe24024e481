#pragma once
// Shared by the libFuzzer harnesses: the readers take paths, so each input
// is written to a file in a private temporary folder first. Only InputError
// is an accepted outcome; any other exception escapes and libFuzzer reports
// it (as it does crashes, leaks, timeouts and allocations over its limit).
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "model/base/error.h"

namespace endoguide::fuzz {

inline const std::filesystem::path& scratchDir() {
  static const std::filesystem::path dir = [] {
    const char* base = std::getenv("TMPDIR");
    std::filesystem::path d = std::filesystem::path(base && *base ? base : "/tmp") /
                              ("endoguide-fuzz-" + std::to_string(getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

// Writes the bytes to scratchDir()/name and returns the path.
inline std::string writeInput(const std::string& name, const std::uint8_t* data, std::size_t size) {
  const std::filesystem::path path = scratchDir() / name;
  std::ofstream(path, std::ios::binary | std::ios::trunc)
      .write(reinterpret_cast<const char*>(data), std::streamsize(size));
  return path.string();
}

// Runs f(); InputError (bad input, exit 2 in the app) is the one accepted failure.
template <class F>
void acceptInputErrors(F&& f) {
  try {
    f();
  } catch (const InputError&) {
  }
}

}  // namespace endoguide::fuzz
