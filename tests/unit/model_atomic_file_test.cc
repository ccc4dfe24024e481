// Atomic output files (model/base/atomic_file): killed writers leave no
// half-written target; their temp files are recognisable and removed by the
// next write into the directory.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <random>
#include <set>
#include <sstream>
#include <thread>

#include "model/base/atomic_file.h"
#include "model/base/error.h"
#include "tests/unit/model_test_util.h"

namespace endoguide {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;

constexpr std::size_t kBytes = 1 << 20;

std::string contents(int k) {
  return std::string(kBytes, char('a' + k % 26));
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A child that rewrites `target` forever (bytes, or through a path writer),
// SIGKILLed after `delay`; returns its pid (reaped).
pid_t killedWriter(const fs::path& target, bool viaPath, std::chrono::microseconds delay) {
  const pid_t pid = fork();
  if (pid == 0) {  // never returns into GoogleTest
    try {
      for (int k = 0;; ++k) {
        if (viaPath)
          writeAtomically(target, [&](const fs::path& tmp) {
            std::ofstream(tmp, std::ios::binary) << contents(k);
          });
        else
          writeBytesAtomically(target, contents(k));
      }
    } catch (...) {
    }
    _exit(1);
  }
  std::this_thread::sleep_for(delay);
  kill(pid, SIGKILL);
  waitpid(pid, nullptr, 0);
  return pid;
}

// The target is absent or complete (one writer's whole contents).
void expectCompleteOrAbsent(const fs::path& target) {
  if (!fs::exists(target)) return;
  const std::string s = slurp(target);
  ASSERT_EQ(s.size(), kBytes);
  EXPECT_EQ(s, std::string(kBytes, s[0]));
}

TEST(AtomicFile, FailedWritesLeaveNothingRepeatedOnesReplace) {
  TempDir dir;
  const auto target = dir.path / "out.json";
  EXPECT_THROW(writeAtomically(target,
                               [](const fs::path& tmp) {
                                 std::ofstream(tmp) << "half";
                                 throw std::runtime_error("killed");
                               }),
               std::runtime_error);
  EXPECT_TRUE(fs::is_empty(dir.path));
  writeBytesAtomically(target, "{}");
  EXPECT_EQ(slurp(target), "{}");
  writeBytesAtomically(target, "[1]");  // replaces
  EXPECT_EQ(slurp(target), "[1]");
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path), fs::directory_iterator()), 1);
  EXPECT_THROW(writeBytesAtomically(dir.path / "missing" / "x.json", "{}"), InputError);
}

TEST(AtomicFile, SigkilledWritersLeaveCompleteFilesAndTempsTheNextWriteRemoves) {
  std::mt19937 rng(12);
  for (const bool viaPath : {false, true}) {
    TempDir dir;
    const fs::path target = dir.path / "result.png";
    std::set<std::string> killedTemps;  // a writer killed before its first write cleans nothing
    for (int round = 0; round < 20; ++round) {
      const pid_t pid =
          killedWriter(target, viaPath, std::chrono::microseconds(rng() % 20000 + 100));
      killedTemps.insert(".result.tmp" + std::to_string(pid) + ".png");
      expectCompleteOrAbsent(target);
      for (const auto& e : fs::directory_iterator(dir.path))
        if (e.path() != target)  // only the dead writers' temps: .result.tmp<pid>.png
          EXPECT_TRUE(killedTemps.count(e.path().filename().string())) << e.path();
    }
    writeBytesAtomically(target, "done");  // the next run's write cleans up
    EXPECT_EQ(slurp(target), "done");
    EXPECT_EQ(std::distance(fs::directory_iterator(dir.path), fs::directory_iterator()), 1)
        << (viaPath ? "path writer" : "bytes writer");
  }
}

TEST(AtomicFile, TempsOfLivingProcessesAndOtherFilesStay) {
  TempDir dir;
  const fs::path mine = atomicTempPath(dir.path / "a.json");  // this process: alive
  std::ofstream(mine) << "in progress";
  std::ofstream(dir.path / "notes.tmp.txt") << "not ours";
  std::ofstream(dir.path / ".hidden") << "not ours";
  fs::create_directory(dir.path / ".frames.tmp999999999");  // no such pid (> pid_max)
  EXPECT_EQ(removeStaleTemps(dir.path), 1);
  EXPECT_TRUE(fs::exists(mine));
  EXPECT_TRUE(fs::exists(dir.path / "notes.tmp.txt"));
  EXPECT_TRUE(fs::exists(dir.path / ".hidden"));
  EXPECT_FALSE(fs::exists(dir.path / ".frames.tmp999999999"));
}

}  // namespace
}  // namespace endoguide
