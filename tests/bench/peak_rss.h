#pragma once
// The process's peak resident set so far, MB: the benchmarks' memory figure.
#include <sys/resource.h>

namespace endoguide {

inline double peakRssMb() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss / 1024.0;
}

}  // namespace endoguide
