// Endoscope specs (assets/endoscopes/): every field validated, the derived
// joint angle computed.
#include "model/instrument/endoscope_spec.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace endoguide;
  const std::string path = fuzz::writeInput("spec.json", data, size);
  fuzz::acceptInputErrors([&] {
    const EndoscopeSpec spec = readEndoscopeSpec(path);
    spec.jointThetaDeg();
    spec.minimumDepth();
  });
  return 0;
}
