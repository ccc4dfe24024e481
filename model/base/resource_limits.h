#pragma once
// Bounded resources: every size a user controls (a count, a resolution, a
// header's dimensions) is checked before anything is allocated, so absurd
// input ends as an InputError (exit 2) naming the key, the value and the
// limit instead of std::bad_alloc or minutes of work. Two kinds of limit:
//  - fixed limits, generous for real use, documented where they are set;
//  - the memory budget: bytes a structure would need against what the
//    process may use (default: the machine's physical memory; the global
//    `--max-memory` option sets it).
#include <cstdint>
#include <string>

namespace endoguide {

// The memory budget, bytes.
std::int64_t memoryBudget();
void setMemoryBudget(std::int64_t bytes);  // > 0

// InputError "<file>: <key> <value>: would need <N> MB, more than the memory
// budget of <M> MB (--max-memory)" if `bytes` exceeds the budget (or is not finite).
void checkMemory(const std::string& file, const std::string& key, const std::string& value,
                 double bytes);

// InputError "<file>[:<line>]: <key> <value>: above the limit of <limit>" if value > limit or NaN.
void checkLimit(const std::string& file, const std::string& key, double value, double limit,
                int line = 0);

// "--max-memory" values: "4G", "512M", "1.5G", "100000000" (bytes). InputError otherwise.
std::int64_t parseByteSize(const std::string& option, const std::string& text);

}  // namespace endoguide
