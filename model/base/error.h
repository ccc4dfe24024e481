#pragma once
// Errors that cross layers and end as exit codes in app/ (DESIGN.md):
// InputError -> 2 (bad input: names the file and the row or field),
// InfeasibleError -> 3 (valid input, but no plan exists). Programmer errors
// are CHECKs (check.h) or std::logic_error and end as exit code 1.
#include <stdexcept>
#include <string>

namespace endoguide {

struct InputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct InfeasibleError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// "file:line: message" (line <= 0 leaves it out).
inline InputError inputError(const std::string& file, int line, const std::string& message) {
  std::string text = file;
  if (line > 0) text.append(":").append(std::to_string(line));
  text.append(": ").append(message);
  return InputError(text);
}

}  // namespace endoguide
