// Input files looked at before they are opened (issue 12): FIFOs, folders and
// missing paths are refused without blocking; JSON keys given twice and
// numbers beyond a double are input errors naming the file, never exit 1.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <chrono>
#include <future>

#include "model/base/error.h"
#include "model/base/input_file.h"
#include "model/base/json_fields.h"
#include "tests/unit/model_test_util.h"

namespace endoguide {
namespace {

using testing::TempDir;

std::string refusal(const std::function<void()>& read) {
  try {
    read();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(InputFile, FifoFolderAndMissingPathAreRefusedWithoutBlocking) {
  TempDir dir;
  const std::string fifo = (dir.path / "scenario.json").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  // Opening the FIFO for reading would block forever: the check must not open it.
  auto read = std::async(std::launch::async, [&] { return refusal([&] { readJsonFile(fifo); }); });
  ASSERT_EQ(read.wait_for(std::chrono::seconds(10)), std::future_status::ready);
  EXPECT_NE(read.get().find("not a regular file"), std::string::npos);
  EXPECT_NE(refusal([&] { checkInputFile(dir.path.string()); }).find("a folder"),
            std::string::npos);
  EXPECT_NE(refusal([&] { checkInputFile((dir.path / "none.json").string()); }).find("not found"),
            std::string::npos);
  EXPECT_FALSE(isRegularFile(fifo));
  EXPECT_TRUE(isRegularFile(dir.file("a.json", "{}")));
  EXPECT_NO_THROW(checkInputFile(dir.file("b.json", "{}")));
}

TEST(InputFile, JsonKeysGivenTwiceAreRefusedAtAnyDepth) {
  TempDir dir;
  const std::string top = dir.file("top.json", R"({"p": 1, "q": 2, "p": 3})");
  EXPECT_NE(refusal([&] { readJsonFile(top); }).find("key 'p' given twice"), std::string::npos);
  const std::string deep = dir.file("deep.json", R"({"a": [{"b": {"c": 1, "c": 1}}]})");
  EXPECT_NE(refusal([&] { readJsonFile(deep); }).find("key 'c' given twice"), std::string::npos);
  // The same key in sibling objects is no duplicate.
  const std::string siblings =
      dir.file("s.json", R"({"a": {"k": 1}, "b": {"k": 2}, "c": [{"k": 3}, {"k": 4}]})");
  EXPECT_EQ(readJsonFile(siblings)["c"][1]["k"], 4);
}

TEST(InputFile, NumbersBeyondADoubleAreInputErrors) {
  TempDir dir;
  const std::string f = dir.file("big.json", R"({"anatomy": {"sdf_spacing_mm": 1e400}})");
  const std::string why = refusal([&] { readJsonFile(f); });
  EXPECT_NE(why.find("big.json"), std::string::npos) << why;
  EXPECT_NE(why.find("beyond the range"), std::string::npos) << why;
}

}  // namespace
}  // namespace endoguide
