#pragma once
// Signed distance fields of voxel masks: the exact Euclidean distance
// transform of Felzenszwalb & Huttenlocher (2012, "Distance transforms of
// sampled functions"), separable, anisotropic voxels, threads over lines;
// and the resampling of a voxel-space SDF onto the world-aligned SdfGrid.
#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <vector>

#include "model/ct/ct_volume.h"
#include "model/geometry/sdf_grid.h"

namespace endoguide {

// In place: f = 0 at feature voxels, +inf elsewhere -> squared distance to
// the nearest feature voxel centre, mm^2 (inf if there is none). Lines are
// split over `threads` (0 = all cores); the result does not depend on it.
// Values >= `cap` (mm^2) may come out as inf (dropped after each axis: a
// caller that clamps them anyway skips the lines far from every feature).
void squaredDistanceTransform(std::vector<float>& f, const Eigen::Vector3i& dims,
                              const Eigen::Vector3d& spacing, int threads = 0,
                              float cap = std::numeric_limits<float>::infinity());

// A signed distance in the voxel frame of a CT, on a box of its voxels.
struct VoxelSdf {
  Eigen::Vector3i lo =
      Eigen::Vector3i::Zero();  // CT voxel index of the box's first voxel (may be < 0)
  Eigen::Vector3i dims = Eigen::Vector3i::Zero();  // voxels of the box
  float band = 0;                                  // |values| <= band, mm
  std::vector<float> values;                       // (dims.prod()) mm, negative inside, i fastest
};

// Signed distance to the mask's boundary (half a voxel beyond the mask's
// voxel centres), mm, on the mask's box [lo, hi] grown by band + 2 voxels;
// voxels beyond the volume are background. Then a light [1 2 1]/4 smoothing
// per axis if `smooth`.
VoxelSdf maskDistance(const std::vector<std::uint8_t>& mask, const CtVolume& ct,
                      const Eigen::Vector3i& lo, const Eigen::Vector3i& hi, float band,
                      bool smooth);

// The world-aligned SdfGrid of spacing `spacing` covering the box, trilinear
// in the voxel SDF (any direction matrix); +band outside the box.
SdfGrid resampleToWorld(const VoxelSdf& sdf, const CtVolume& ct, double spacing);

}  // namespace endoguide
