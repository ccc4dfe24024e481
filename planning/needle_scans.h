#pragma once
// Scans S^T(p) = f(p, T) of the target from every viewpoint (Def. 2.2.1):
// the needle parameters that reach each target point from each candidate
// first-sleeve frame, with the tip model f_free or f_coll (Experiment 2.5).
#include <Eigen/Geometry>
#include <vector>

#include "model/geometry/sdf_grid.h"
#include "model/instrument/tip_alignment.h"
#include "planning/scans.h"

namespace endoguide {

enum class TipModel { Free, Collision };

struct ScanOptions {
  TipModel model = TipModel::Collision;  // f_coll needs the SDF
  double wallMarginMm = 0;  // f_coll: the tip's axis keeps this clearance from the wall, mm
  double alphaZeroDeg = 0;  // subtracted from every alpha (the rotation zero), deg
  int threads = 0;          // 0 = hardware; the result does not depend on it
};

// Rows in viewpoint order, target order within a viewpoint.
// `passiveDirections` (empty: straight tips) are the second sleeves' axes
// in each first sleeve's frame, where f_coll's swing starts. Alphas are
// wrapped into (-180, 180], or, if their circular mean m is more than 90
// deg from 0, into (m - 180, m + 180] so that no scan is cut in two. All
// values are quantized to 1e-6 (deg, mm), as scans.csv stores them.
Scans scanTargets(const TipGeometry& tip, const std::vector<Eigen::Isometry3d>& worldFromSleeve1,
                  const std::vector<Eigen::Vector3d>& targets, const SdfGrid* sdf,
                  const ScanOptions& options,
                  const std::vector<Eigen::Vector3d>& passiveDirections = {});

// The alpha window's centre scanTargets used (0 or the circular mean), deg.
double alphaWindowCenter(const Scans& scans);

}  // namespace endoguide
