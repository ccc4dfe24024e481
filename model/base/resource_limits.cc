#include "model/base/resource_limits.h"

#include <unistd.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "model/base/error.h"

namespace endoguide {

namespace {

std::int64_t physicalMemory() {
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGESIZE);
  return pages > 0 && page > 0 ? std::int64_t(pages) * page : std::int64_t(8) << 30;
}

std::atomic<std::int64_t>& budget() {
  static std::atomic<std::int64_t> bytes{physicalMemory()};
  return bytes;
}

std::string number(double v) {
  char s[64];
  std::snprintf(s, sizeof s, "%.6g", v);
  return s;
}

}  // namespace

std::int64_t memoryBudget() {
  return budget().load();
}

void setMemoryBudget(std::int64_t bytes) {
  if (bytes > 0) budget().store(bytes);
}

void checkMemory(const std::string& file, const std::string& key, const std::string& value,
                 double bytes) {
  const double limit = double(memoryBudget());
  if (bytes <= limit) return;  // NaN fails too
  throw inputError(file, 0,
                   key + " " + value + ": would need " + number(bytes / (1 << 20)) +
                       " MB, more than the memory budget of " + number(limit / (1 << 20)) +
                       " MB (--max-memory)");
}

void checkLimit(const std::string& file, const std::string& key, double value, double limit,
                int line) {
  if (value <= limit) return;
  throw inputError(file, line, key + " " + number(value) + ": above the limit of " + number(limit));
}

std::int64_t parseByteSize(const std::string& option, const std::string& text) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  double scale = 1;
  const std::string unit = end ? std::string(end) : "";
  if (unit == "K" || unit == "k")
    scale = 1 << 10;
  else if (unit == "M" || unit == "m")
    scale = 1 << 20;
  else if (unit == "G" || unit == "g")
    scale = double(1 << 30);
  else if (unit == "T" || unit == "t")
    scale = double(1 << 30) * 1024;
  else if (!unit.empty())
    end = nullptr;
  if (end == nullptr || end == text.c_str() || !(v > 0) || !std::isfinite(v * scale) ||
      v * scale > 9e18)
    throw inputError(option, 0, "'" + text + "': expected a size in bytes, e.g. 4G or 512M");
  return std::int64_t(v * scale);
}

}  // namespace endoguide
