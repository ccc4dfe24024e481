#pragma once
// Libraries only a few commands need (FFmpeg for MP4 movies, GDCM for DICOM)
// live in modules loaded on first use: `endoguide --help`, `demo` and `plan`
// do not pay the dynamic loader's ~130 ms for their ~140 libraries (issue 17).
// A module is found like the assets (asset_dir.h): lib/endoguide/<file>
// beside the executable or one or two folders above it (`cmake --install`
// puts it in <prefix>/lib/endoguide; the build tree mirrors that). A module
// needs no symbol of the executable: it exports one extern "C" factory whose
// object's virtual methods take std and primitive types only, and errors
// come back as data (ModuleError), thrown as endoguide's errors by the caller.
#include <string>

namespace endoguide {

// An error inside a module, as data: the caller throws what it always threw.
struct ModuleError {
  enum Kind { kNone, kInput, kRuntime };
  Kind kind = kNone;
  std::string message;
  std::string where;  // the file or folder it is about; "" for the caller's
  explicit operator bool() const { return kind != kNone; }
};

// The address of `symbol` in lib/endoguide/<file>, dlopen'd (once per
// process: the loader counts, and it is never closed). std::runtime_error
// naming the paths tried and dlerror() if the module cannot be loaded (a
// broken installation, exit 1).
void* moduleSymbol(const std::string& file, const char* symbol);

// A module's error thrown as the caller always threw it: InputError naming
// `where` (the error's own, if it has one), runtime_error for kRuntime;
// nothing for kNone.
void throwModuleError(const ModuleError& error, const std::string& where);

}  // namespace endoguide
