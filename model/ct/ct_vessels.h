#pragma once
// Contrast-filled vessels near a TBNA target, and the distance to them.
// Seed-free: every voxel of the contrast window (+150..+600 HU: enhanced
// blood; unenhanced blood, soft tissue and nodes stay below +100, cortical
// bone and metal above) within a box around the target, grouped into
// 6-connected regions, kept by size rules: at least minVolumeMm3 (noise and
// calcified specks are smaller than a 3 mm vessel 4 mm long), and not
// enclosed by bone (a region whose outer layer is mostly above
// boneShellHu is the marrow of a vertebra or rib, not a vessel). A CT
// without one region of at least contrastVolumeMm3 (an aorta or pulmonary
// artery, > 1 cm^3) near the target is taken as non-contrast: no map.
#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "model/ct/ct_volume.h"

namespace endoguide {

struct VesselOptions {
  double loHu = 150, hiHu = 600;    // contrast window, HU
  double radiusMm = 60;             // box half-edge around the target centre, mm
  double minVolumeMm3 = 30;         // smaller regions are noise or calcification, mm^3
  double contrastVolumeMm3 = 1000;  // a contrast CT shows one region this big near the target
  double boneShellHu = 700;         // cortical bone, HU
  double boneShellShare = 0.3;      // outer layer share above boneShellHu that makes it bone
  double capMm = 40;                // distances beyond this are reported as this, mm
  int threads = 0;                  // distance transform lines; the result does not depend on it
};

struct VesselMap {
  bool contrast = false;                         // a contrast CT: vessels found and mapped
  std::string note;                              // what was found, or why there is no map, in words
  int regions = 0;                               // vessel regions kept
  int rejectedSmall = 0, rejectedBone = 0;       // regions dropped by the size and bone rules
  double volumeMm3 = 0;                          // vessel volume kept, mm^3
  Eigen::Vector3i lo = Eigen::Vector3i::Zero();  // CT voxel of the box's first voxel
  Eigen::Vector3i dims = Eigen::Vector3i::Zero();  // box voxels
  std::vector<std::uint8_t> mask;                  // (dims.prod()) 1 = vessel, i fastest
  std::vector<float> distanceMm;  // (dims.prod()) to the nearest vessel voxel centre, <= capMm
  double halfVoxelMm = 0;         // half the largest voxel edge, mm
  double capMm = 0;

  // Clearance of a world point from the vessels: the distance to the nearest
  // vessel voxel centre less half a voxel (about the vessel's surface), mm,
  // >= 0; capMm outside the box or without a map.
  double clearance(const CtVolume& ct, const Eigen::Vector3d& worldMm) const;
};

VesselMap mapVessels(const CtVolume& ct, const Eigen::Vector3d& targetMm,
                     const VesselOptions& options = {});

}  // namespace endoguide
