// Branch tables, both formats (model/anatomy/branch_table.h): the Schmidt
// tree's and the simple id,parent,radius_mm,... one.
#include "model/anatomy/branch_table.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace endoguide;
  const std::string path = fuzz::writeInput("tree.csv", data, size);
  fuzz::acceptInputErrors([&] {
    if (isBranchTable(path)) readBranchTable(path);
  });
  return 0;
}
