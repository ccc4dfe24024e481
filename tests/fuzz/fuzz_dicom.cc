// A DICOM series of one file (model/ct/ct_dicom.h, GDCM): the input is the file.
#include <filesystem>

#include "model/base/resource_limits.h"
#include "model/ct/ct_io.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace endoguide;
  static const std::filesystem::path dir = [] {
    setMemoryBudget(std::int64_t(512) << 20);
    const std::filesystem::path d = fuzz::scratchDir() / "series";
    std::filesystem::create_directories(d);
    return d;
  }();
  const std::string file = fuzz::writeInput("series/slice.dcm", data, size);
  fuzz::acceptInputErrors([&] { readCtVolume(dir.string()); });
  return 0;
}
