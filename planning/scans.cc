#include "planning/scans.h"

#include <cstdio>
#include <fstream>
#include <sstream>

#include "model/base/atomic_file.h"
#include "model/base/error.h"

namespace endoguide {

std::string scansCsv(const Scans& scans) {
  std::string text = "alpha_deg,beta_deg,d_mm,viewpoint\n";
  text.reserve(text.size() + scans.rows() * 40);
  char line[128];
  for (std::size_t i = 0; i < scans.rows(); ++i) {
    const int n = std::snprintf(line, sizeof line, "%.6f,%.6f,%.6f,%d\n", scans.alphaDeg[i],
                                scans.betaDeg[i], scans.dMm[i], scans.viewpoint[i] + 1);
    text.append(line, n);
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
