#include "planning/scans.h"

#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "model/base/atomic_file.h"
#include "model/base/error.h"

namespace endoguide {

namespace {

// "%.6f" of v into `at` (room for 320 chars). A value scanTargets quantized (v is the double
// nearest to k / 1e6, |v| < 1e9) prints as k's digits: v is within half an ulp (< 6e-8) of
// k / 1e6, so rounding v to 6 decimals gives k / 1e6 exactly; three times cheaper than
// std::to_chars, which any other value goes to (the same bytes either way).
char* putFixed6(char* at, char* end, double v) {
  if (std::abs(v) < 1e9) {
    const double k = std::round(v * 1e6);
    if (k / 1e6 == v) {
      if (std::signbit(v)) *at++ = '-';
      std::uint64_t m = std::uint64_t(std::abs(k));
      const std::uint64_t whole = m / 1000000;
      m %= 1000000;
      at = std::to_chars(at, end, whole).ptr;
      *at++ = '.';
      for (int i = 5; i >= 0; --i, m /= 10) at[i] = char('0' + m % 10);
      return at + 6;
    }
  }
  return std::to_chars(at, end, v, std::chars_format::fixed, 6).ptr;
}

}  // namespace

std::string scansCsv(const Scans& scans) {
  std::string text = "alpha_deg,beta_deg,d_mm,viewpoint\n";
  text.reserve(text.size() + scans.rows() * 40);
  // "%.6f"'s bytes (both round the exact binary value) at a fraction of snprintf's cost:
  // 400 k rows took 0.6 s of the demo's wall time with snprintf.
  char line[1024];  // room for three of any double in fixed notation (<= 317 chars each)
  char* const end = line + sizeof line;
  for (std::size_t i = 0; i < scans.rows(); ++i) {
    char* at = putFixed6(line, end, scans.alphaDeg[i]);
    *at++ = ',';
    at = putFixed6(at, end, scans.betaDeg[i]);
    *at++ = ',';
    at = putFixed6(at, end, scans.dMm[i]);
    *at++ = ',';
    at = std::to_chars(at, end, scans.viewpoint[i] + 1).ptr;
    *at++ = '\n';
    text.append(line, at);
  }
  return text;
}

void writeScansCsv(const Scans& scans, const std::filesystem::path& path) {
  writeTextAtomically(path, scansCsv(scans));
}

Scans readScansCsv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw inputError(path, 0, "cannot open");
  Scans scans;
  std::string line;
  int lineNo = 0;
  while (std::getline(in, line)) {
    ++lineNo;
    if (lineNo == 1 && line.rfind("alpha_deg", 0) == 0) continue;
    if (line.empty()) continue;
    double a, b, d;
    int p;
    char tail;
    if (std::sscanf(line.c_str(), "%lf,%lf,%lf,%d%c", &a, &b, &d, &p, &tail) != 4 || p < 1)
      throw inputError(path, lineNo, "expected alpha_deg,beta_deg,d_mm,viewpoint (viewpoint >= 1)");
    scans.add(a, b, d, p - 1);
    scans.viewpoints = std::max(scans.viewpoints, p);
  }
  return scans;
}

}  // namespace endoguide
