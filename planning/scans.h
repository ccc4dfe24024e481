#pragma once
// Scans of the target from every viewpoint (Def. 2.2.1), stored as the rows
// I = (x, y, z, p) of Equation 2.12: one needle parameter per (viewpoint,
// reachable target point).
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

namespace endoguide {

// Rounds to the nearest multiple of 1e-6: exactly what "%.6f" prints and strtod reads back.
inline double quantizeMicro(double v) {
  return std::round(v * 1e6) / 1e6;
}

struct Scans {
  int viewpoints = 0;            // |P|, number of candidate positions
  std::vector<double> alphaDeg;  // (l) shaft rotation, deg, signed (-180, 180]
  std::vector<double> betaDeg;   // (l) tip deflection from a straight tip, deg
  std::vector<double> dMm;       // (l) needle length beyond the working-channel outlet, mm
  std::vector<int> viewpoint;    // (l) 0-based viewpoint index (1-based in CSV, Eq. 2.12)

  std::size_t rows() const { return viewpoint.size(); }
  void add(double alpha, double beta, double d, int p) {
    alphaDeg.push_back(alpha), betaDeg.push_back(beta), dMm.push_back(d), viewpoint.push_back(p);
  }
  void reserve(std::size_t n) {
    alphaDeg.reserve(n), betaDeg.reserve(n), dMm.reserve(n), viewpoint.reserve(n);
  }
};

// CSV text "alpha_deg,beta_deg,d_mm,viewpoint" with viewpoints 1..|P|;
// numbers with 6 decimals. Scans from scanTargets are quantized to 1e-6,
// so the file reads back to the very doubles the needles were chosen from
// (an independent Algorithm 2.1 on the CSV gets the same grid and cells).
std::string scansCsv(const Scans& scans);
void writeScansCsv(const Scans& scans, const std::filesystem::path& path);

// Reads such a CSV (InputError naming the file and line on bad rows).
// `viewpoints` = the largest viewpoint number in the file.
Scans readScansCsv(const std::string& path);

}  // namespace endoguide
