#pragma once
// Scans of the target from every viewpoint (Def. 2.2.1), stored as the rows
// I = (x, y, z, p) of Equation 2.12: one needle parameter per (viewpoint,
// reachable target point).
#include <filesystem>
#include <string>
#include <vector>

namespace endoguide {

struct Scans {
  int viewpoints = 0;             // |P|, number of candidate positions
  std::vector<double> alphaDeg;   // (l) shaft rotation, deg, signed (-180, 180]
  std::vector<double> betaDeg;    // (l) tip deflection from a straight tip, deg
  std::vector<double> dMm;        // (l) needle length beyond the working-channel outlet, mm
  std::vector<int> viewpoint;     // (l) 0-based viewpoint index (1-based in CSV, Eq. 2.12)

  std::size_t rows() const { return viewpoint.size(); }
  void add(double alpha, double beta, double d, int p) {
    alphaDeg.push_back(alpha), betaDeg.push_back(beta), dMm.push_back(d), viewpoint.push_back(p);
  }
  void reserve(std::size_t n) {
    alphaDeg.reserve(n), betaDeg.reserve(n), dMm.reserve(n), viewpoint.reserve(n);
  }
};

// CSV text "alpha_deg,beta_deg,d_mm,viewpoint" with viewpoints 1..|P|;
// numbers with 9 significant digits (round-trips the grid assignment).
std::string scansCsv(const Scans& scans);
void writeScansCsv(const Scans& scans, const std::filesystem::path& path);

// Reads such a CSV (InputError naming the file and line on bad rows).
// `viewpoints` = the largest viewpoint number in the file.
Scans readScansCsv(const std::string& path);

}  // namespace endoguide
