// CT volumes with a header (model/ct/ct_io.h): the first byte picks NIfTI
// (.nii, .nii.gz), NRRD (.nrrd, .nhdr) or MetaImage (.mha, .mhd); the rest
// is the file. Detached headers may name a data file: "ct.raw" holds a few
// voxels beside them, anything else must be refused.
#include "model/base/resource_limits.h"
#include "model/ct/ct_io.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace endoguide;
  if (size < 1) return 0;
  static const bool once = [] {
    setMemoryBudget(std::int64_t(512) << 20);  // under libFuzzer's malloc limit
    const std::uint8_t raw[4096] = {};
    fuzz::writeInput("ct.raw", raw, sizeof raw);
    return true;
  }();
  (void)once;
  static const char* const kExtensions[] = {".nii", ".nii.gz", ".nrrd", ".nhdr", ".mha", ".mhd"};
  const std::string path =
      fuzz::writeInput(std::string("ct") + kExtensions[data[0] % 6], data + 1, size - 1);
  fuzz::acceptInputErrors([&] { readCtVolume(path); });
  return 0;
}
