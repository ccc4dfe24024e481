#pragma once
// Airway lumen segmentation of a CT: the trachea seed (a dark, round tube
// in the top slices), then explosion-controlled region growing (Mori et al.
// 1996, "Automated extraction and visualization of bronchus from 3D CT
// images of lung"; Kiraly et al. 2002): the region connected to the seed
// below a threshold, the threshold raised in steps while the volume grows
// smoothly, and the last threshold before a step that multiplies the volume
// (a leak into the lung parenchyma) kept. One priority flood (a bucket queue
// over HU) gives the region at every threshold at once, and stops as soon
// as a step explodes, so a leak costs at most the explosion's first voxels.
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "model/ct/ct_volume.h"

namespace endoguide {

struct SegmentationOptions {
  double startHu = -950;           // first threshold evaluated, HU
  double maxHu = -300;             // the threshold is never raised beyond this, HU
  double stepHu = 10;              // threshold step, HU
  double explosionRatio = 2.0;     // a step multiplying the volume by more is a leak
  double minVolumeMm3 = 2000;      // the ratio test starts once the region is this big, mm^3
  double maxStartVolumeMm3 = 5e5;  // a larger region at startHu: the seed is not in an airway, mm^3
  double surfaceHu = -500;         // the wall: the mask's outer layer is moved to this level (near
                                   // the mean of air and wall), one voxel at most, HU
};

struct AirwaySegmentation {
  std::vector<std::uint8_t> mask;                      // (ct.voxels()) 1 = lumen, i fastest
  Eigen::Vector3i lo, hi;                              // voxel box of the mask, inclusive
  Eigen::Vector3i seed;                                // the voxel the region grew from
  double thresholdHu = 0;                              // the threshold kept, HU
  bool leakStopped = false;                            // a leak was detected and stopped
  std::int64_t voxels = 0;                             // voxels in the mask (after hole filling)
  std::vector<std::pair<double, std::int64_t>> curve;  // (threshold HU, region voxels) per step
};

// A point inside the trachea, mm: the centre of the most tube-like dark
// round region in the upper slices. InputError if there is none.
Eigen::Vector3d findTracheaSeed(const CtVolume& ct);

// Region growing from `seedMm` (which must be inside the volume and in air),
// then hole filling (enclosed cavities) and a light smoothing (background
// voxels with >= 4 of 6 face neighbours in the lumen join it).
AirwaySegmentation segmentAirway(const CtVolume& ct, const Eigen::Vector3d& seedMm,
                                 const SegmentationOptions& options = {});

// Fills the background cavities of `mask` not connected to the border of
// the box [lo, hi] grown by one voxel; returns the voxels filled.
std::int64_t fillCavities(std::vector<std::uint8_t>& mask, const Eigen::Vector3i& dims,
                          const Eigen::Vector3i& lo, const Eigen::Vector3i& hi);

}  // namespace endoguide
