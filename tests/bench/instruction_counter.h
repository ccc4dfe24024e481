#pragma once
// This thread's user-space instruction count (perf_event_open), -1 where the
// kernel does not allow it; with `withThreads`, also of the threads it starts
// after the counter (inherit). Unlike time, the same under any load.
#include <linux/perf_event.h>
#include <sys/syscall.h>
#include <unistd.h>

namespace endoguide {

class InstructionCounter {
 public:
  explicit InstructionCounter(bool withThreads = false) {
    perf_event_attr a{};
    a.size = sizeof a;
    a.type = PERF_TYPE_HARDWARE;
    a.config = PERF_COUNT_HW_INSTRUCTIONS;
    a.exclude_kernel = 1;
    a.exclude_hv = 1;
    a.inherit = withThreads ? 1 : 0;
    fd_ = int(syscall(SYS_perf_event_open, &a, 0, -1, -1, 0));
  }
  ~InstructionCounter() {
    if (fd_ >= 0) close(fd_);
  }
  InstructionCounter(const InstructionCounter&) = delete;
  InstructionCounter& operator=(const InstructionCounter&) = delete;
  long long read() const {
    long long n = -1;
    if (fd_ < 0 || ::read(fd_, &n, sizeof n) != sizeof n) return -1;
    return n;
  }

 private:
  int fd_ = -1;
};

}  // namespace endoguide
