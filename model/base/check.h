#pragma once
// Programmer errors: CHECK(condition) states an invariant the code relies on
// (array sizes agree, an index lies inside the grid). Active in debug builds
// and in sanitizer builds (ENDOGUIDE_CHECKS, set by ENDOGUIDE_SANITIZE,
// ENDOGUIDE_TSAN and ENDOGUIDE_FUZZ); compiled out of release builds, so hot
// loops may use it. A failed check throws std::logic_error
// ("file:line: check failed: condition"): exit 1 in app/, a crash to the
// fuzz harnesses (they accept only InputError). Bad input is never a CHECK:
// it is an InputError naming the file and field (error.h).
#include <stdexcept>
#include <string>

namespace endoguide {

[[noreturn]] inline void checkFailed(const char* file, int line, const char* condition) {
  throw std::logic_error(std::string(file) + ":" + std::to_string(line) +
                         ": check failed: " + condition);
}

}  // namespace endoguide

#ifdef CHECK
#error "CHECK is already defined (model/base/check.h defines endoguide's)"
#endif
#if !defined(NDEBUG) || defined(ENDOGUIDE_CHECKS)
#define ENDOGUIDE_CHECKS_ACTIVE 1
#define CHECK(condition) \
  ((condition) ? void(0) : ::endoguide::checkFailed(__FILE__, __LINE__, #condition))
#else
#define ENDOGUIDE_CHECKS_ACTIVE 0
#define CHECK(condition) void(sizeof(bool(condition)))  // compiled out, still type-checked
#endif
