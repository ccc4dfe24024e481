#pragma once
// The target domain T^Delta (Section 2.1.1): a point cloud in world mm,
// from an ellipsoid (the lymph node of Experiment 2.5: 10 x 4 mm, 5000
// points), from the inside of a closed lesion mesh, or from a lesion
// segmented in the CT itself.
#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "model/geometry/triangle_mesh.h"

namespace endoguide {

struct TargetEllipsoid {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();     // world, mm
  Eigen::Vector3d semiAxes = Eigen::Vector3d(5, 2, 2);  // along axes' columns, mm
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();   // columns: unit principal axes (world)
  int points = 5000;                                    // |T^Delta|
  std::uint64_t seed = 1;                               // sampling seed
};

// Points uniformly inside the ellipsoid, the same for the same seed on
// every platform (mt19937_64 with our own conversion to [0, 1)).
std::vector<Eigen::Vector3d> sampleEllipsoid(const TargetEllipsoid& e);

// Points uniformly inside a closed triangle mesh (inside = odd ray-crossing
// count). Throws std::invalid_argument if the mesh encloses no volume.
std::vector<Eigen::Vector3d> sampleInsideMesh(const TriangleMesh& mesh, int points,
                                              std::uint64_t seed = 1);

// Points uniformly inside a union of voxel boxes (a lesion's mask): the
// voxels' centres and the box's edge vectors (columns: direction x spacing, mm).
std::vector<Eigen::Vector3d> sampleInsideVoxels(const std::vector<Eigen::Vector3d>& centres,
                                                const Eigen::Matrix3d& edges, int points,
                                                std::uint64_t seed = 1);

// The lesion grown from `seedMm` in the CT at `ctPath` within [loHu, hiHu]
// (model/ct/ct_lesion.h: InputError naming the CT if the seed is not in the
// window or the region leaks), `points` samples inside its voxels.
std::vector<Eigen::Vector3d> lesionTargetPoints(const std::string& ctPath,
                                                const Eigen::Vector3d& seedMm, double loHu,
                                                double hiHu, int points, std::uint64_t seed = 1);

// The target's size as a radiologist reports it, from its points (uniform
// inside it): the ellipsoid with the same second moments (exact for an
// ellipsoid: semi-axis a = sqrt(5 lambda)).
struct TargetMetrics {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();       // world, mm
  Eigen::Vector3d diametersMm = Eigen::Vector3d::Zero();  // the three diameters, longest first, mm
  double shortAxisMm = 0;  // shortest diameter of the central axial (LPS z) cross-section, mm
  double volumeMl = 0;     // of that ellipsoid, mL
};

// Metrics of a point cloud of at least 4 points (else zeros).
TargetMetrics targetMetrics(const std::vector<Eigen::Vector3d>& points);

// Uniform [0, 1) from a 64-bit generator word, platform-independent.
inline double unitFromBits(std::uint64_t bits) {
  return double(bits >> 11) * 0x1.0p-53;
}

}  // namespace endoguide
