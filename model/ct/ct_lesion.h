#pragma once
// A lesion (the TBNA target) segmented from a CT: 6-connected region growing
// from a seed within an HU window, bounded by a radius (a region reaching it
// has leaked into tissue of the same density), cavities filled; its voxel
// mask, surface mesh and point cloud, all in the world frame (LPS, mm).
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "model/ct/ct_volume.h"
#include "model/geometry/triangle_mesh.h"

namespace endoguide {

struct LesionOptions {
  double loHu = -400, hiHu = 400;  // HU window of the lesion (the lung/lesion edge lies near -400)
  double maxRadius = 40;           // mm from the seed; reaching it is a leak (InputError)
};

struct SegmentedLesion {
  std::vector<std::int64_t> voxels;     // CT voxel indices of the mask
  std::vector<Eigen::Vector3d> points;  // (voxels.size()) voxel centres, mm: the point cloud
  TriangleMesh mesh;                    // surface, mm, normals out of the lesion
  Eigen::Vector3d center;               // centroid, mm
  double volumeMm3 = 0;                 // mm^3
};

// InputError if the seed is outside the volume or outside the window, or the
// region leaks beyond maxRadius.
SegmentedLesion segmentLesion(const CtVolume& ct, const Eigen::Vector3d& seedMm,
                              const LesionOptions& options = {});

}  // namespace endoguide
