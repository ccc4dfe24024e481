#include "model/base/lazy_module.h"

#include <dlfcn.h>

#include <filesystem>
#include <stdexcept>
#include <system_error>

#include "model/base/asset_dir.h"
#include "model/base/error.h"

namespace endoguide {

namespace fs = std::filesystem;

void* moduleSymbol(const std::string& file, const char* symbol) {
  std::string tried;
  for (const fs::path& candidate : installedCandidates(fs::path("lib") / "endoguide" / file)) {
    std::error_code ec;
    if (!fs::exists(candidate, ec)) {
      tried += (tried.empty() ? "" : ", ") + candidate.string();
      continue;
    }
    void* handle = dlopen(candidate.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle)
      throw std::runtime_error("cannot load endoguide's module " + candidate.string() + ": " +
                               dlerror());
    void* address = dlsym(handle, symbol);
    if (!address)
      throw std::runtime_error("endoguide's module " + candidate.string() + " has no " + symbol +
                               " (a module of another version?)");
    return address;
  }
  throw std::runtime_error("endoguide's module " + file + " is not installed (looked in " + tried +
                           "; run cmake --install)");
}

void throwModuleError(const ModuleError& error, const std::string& where) {
  const std::string& about = error.where.empty() ? where : error.where;
  if (error.kind == ModuleError::kInput) throw inputError(about, 0, error.message);
  if (error.kind == ModuleError::kRuntime) throw std::runtime_error(error.message + ": " + about);
}

}  // namespace endoguide
