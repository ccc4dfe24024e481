#pragma once
// The geometry filter (Alg. 1.8, Def. 1.4.7-1.4.8) answered from the lumen
// SDF: a link (base b, unit axis z, length l, radius r) is inside when
// sdf(b + t z) <= -r at the N + 1 axis samples t = i l / N, N = ceil(l / h):
// the sphere of radius r around every sample lies in the lumen, so does the
// cylinder between them (up to the sampling). inside() visits only some
// samples: a sample with margin m = -sdf - r >= 0 proves the next
// m / kLipschitz mm, since the trilinear SDF changes by at most
// kLipschitz mm per mm. The bounding tube filter (Alg. 1.7) is
// BoundingTube::contains on the link's origin.
#include <Eigen/Core>
#include <algorithm>
#include <cmath>

#include "model/geometry/sdf_grid.h"

namespace endoguide {

struct GeometryFilter {
  static constexpr double kLipschitz = 2.0;  // > sqrt(3), the trilinear bound for a 1-Lipschitz SDF
  const SdfGrid* sdf = nullptr;
  double spacing = 1.0;  // h: the longest gap between axis samples, mm

  static int samples(double length, double h) {
    return std::max(1, int(std::ceil(length / h - 1e-9)));
  }

  bool inside(const Eigen::Vector3d& base, const Eigen::Vector3d& z, double length,
              double radius) const {
    const int n = samples(length, spacing);
    const double dt = length / n, skip = 1.0 / (kLipschitz * dt);
    for (int i = 0; i <= n;) {
      const double margin = -double(sdf->value(base + (i * dt) * z)) - radius;
      if (margin < 0) return false;
      i += 1 + int(margin * skip);
    }
    return true;
  }

  // Every sample, no skipping: the filter's definition (for tests).
  bool insideAllSamples(const Eigen::Vector3d& base, const Eigen::Vector3d& z, double length,
                        double radius) const {
    return clearance(base, z, length, radius) >= 0;
  }

  // Smallest margin -sdf - r over all samples, mm (negative: outside).
  double clearance(const Eigen::Vector3d& base, const Eigen::Vector3d& z, double length,
                   double radius) const {
    const int n = samples(length, spacing);
    double m = INFINITY;
    for (int i = 0; i <= n; ++i)
      m = std::min(m, -double(sdf->value(base + (i * length / n) * z)) - radius);
    return m;
  }
};

// The automatic sample spacing for the thinnest link radius, mm.
inline double defaultSampleSpacing(double minRadius, double sdfSpacing) {
  return std::clamp(std::min(minRadius / 2, sdfSpacing), 0.1, 2.0);
}

}  // namespace endoguide
