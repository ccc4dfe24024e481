#pragma once
// For the tests that FFmpeg and GDCM load on first use (model/base/lazy_module.h):
// whether a library is mapped in this process, and a test run again alone in
// a fresh process (a test binary's earlier tests may have loaded it already).
#include <link.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>

namespace endoguide::testing {

// True if a shared object whose file name starts with `prefix`
// ("libavformat.so") is mapped (dl_iterate_phdr: what the loader has loaded).
inline bool libraryMapped(const char* prefix) {
  struct Search {
    const char* prefix;
    bool found;
  } search{prefix, false};
  dl_iterate_phdr(
      [](dl_phdr_info* info, std::size_t, void* data) {
        auto* s = static_cast<Search*>(data);
        const char* name = info->dlpi_name ? info->dlpi_name : "";
        const char* base = std::strrchr(name, '/');
        base = base ? base + 1 : name;
        if (std::strncmp(base, s->prefix, std::strlen(s->prefix)) == 0) s->found = true;
        return 0;
      },
      &search);
  return search.found;
}

inline constexpr const char* kFreshProcess = "ENDOGUIDE_TEST_FRESH_PROCESS";

// True inside the fresh process runAlone() started.
inline bool inFreshProcess() {
  return std::getenv(kFreshProcess) != nullptr;
}

// Runs this test binary again with only `test` ("Suite.Name"); its exit status.
inline int runAlone(const std::string& test) {
  const std::string exe = std::filesystem::read_symlink("/proc/self/exe").string();
  const std::string filter = "--gtest_filter=" + test;
  const pid_t pid = fork();
  if (pid == 0) {
    setenv(kFreshProcess, "1", 1);
    unsetenv("GTEST_TOTAL_SHARDS");  // CI runs shards: the one test must run
    unsetenv("GTEST_SHARD_INDEX");
    execl(exe.c_str(), exe.c_str(), filter.c_str(), "--gtest_brief=1", static_cast<char*>(nullptr));
    _exit(127);
  }
  int status = 0;
  if (pid < 0 || waitpid(pid, &status, 0) != pid) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

}  // namespace endoguide::testing
