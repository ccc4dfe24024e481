#include "planning/scans.h"

#include <charconv>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "model/base/atomic_file.h"
#include "model/base/error.h"

namespace endoguide {

std::string scansCsv(const Scans& scans) {
  std::string text = "alpha_deg,beta_deg,d_mm,viewpoint\n";
  text.reserve(text.size() + scans.rows() * 40);
  // std::to_chars gives "%.6f"'s bytes (both round the exact binary value) at a
  // tenth of snprintf's cost: 400 k rows took 0.6 s of the demo's wall time.
  char line[1024];  // room for three of any double in fixed notation (<= 317 chars each)
  const auto put = [&](char* at, double v) {
    return std::to_chars(at, line + sizeof line, v, std::chars_format::fixed, 6).ptr;
  };
  for (std::size_t i = 0; i < scans.rows(); ++i) {
    char* at = put(line, scans.alphaDeg[i]);
    *at++ = ',';
    at = put(at, scans.betaDeg[i]);
    *at++ = ',';
    at = put(at, scans.dMm[i]);
    *at++ = ',';
    at = std::to_chars(at, line + sizeof line, scans.viewpoint[i] + 1).ptr;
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
