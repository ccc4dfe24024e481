// Scenario JSON (assets/scenarios/README.md): the top-level keys and the
// model section, read against the GIF-100 spec. No anatomy is built.
#include "model/base/asset_dir.h"
#include "model/instrument/endoscope_spec.h"
#include "model/scenario/instrument_scenario.h"
#include "model/scenario/scenario.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace endoguide;
  static const EndoscopeSpec spec = readEndoscopeSpec(assetPath("endoscopes/olympus-gif-100.json"));
  const std::string path = fuzz::writeInput("scenario.json", data, size);
  fuzz::acceptInputErrors([&] {
    const Scenario scenario = readScenario(path);
    const JsonFields fields = scenario.fields();
    if (fields.has("model")) readModelParams(fields.object("model"), spec);
  });
  return 0;
}
