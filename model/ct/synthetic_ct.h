#pragma once
// Synthetic chest CTs made from a branch table, the test data of the CT
// pipeline: each branch a lumen of air inside a wall, in lung parenchyma,
// soft tissue around the trachea and main bronchi, a spherical lesion in the
// lung beside an airway; partial volume (voxel coverage of each interface),
// a Gaussian point spread and Gaussian noise. World frame = the tree's (LPS, mm).
#include <Eigen/Core>
#include <optional>

#include "model/anatomy/centerline.h"
#include "model/ct/ct_volume.h"

namespace endoguide {

struct SyntheticCtOptions {
  double spacing = 0.8;  // voxel edge, mm (in-plane; isotropic if sliceFactor = 1)
  int sliceFactor =
      1;  // thick slices: the mean of this many voxels along z (spacing * sliceFactor)
  int maxGeneration = 1000;  // deeper branches are left out of the tree
  double margin = 12;        // mm of lung around the tree (the trachea leaves the top)
  std::optional<Eigen::Vector3i>
      dims;  // fixed voxel counts (centred on the tree), else from the tree
  double airHu = -1000, wallHu = 40, lungHu = -850, tissueHu = 40, lesionHu = 30;  // HU
  double wallFraction = 0.25,
         wallMin = 0.3;      // wall thickness = wallFraction * radius + wallMin, mm
  double tissueRadius = 12;  // soft tissue this far around the trachea and main bronchi walls, mm
  double lesionRadius = 6;   // mm; 0 = no lesion
  std::optional<Eigen::Vector3d> lesionCenter;  // mm; default: in the lung beside a lobar bronchus
  double blurSigma = 0.5;                       // point spread, Gaussian sigma, mm
  double noiseSigma = 20;                       // image noise, HU (sd)
  unsigned seed = 1;                            // noise seed (the volume depends on nothing else)
  // A clinical look (issue 10): a chest CT starts near the thoracic inlet,
  // its field of view cuts the lungs laterally, contrast fills the vessels.
  std::optional<double> cropAboveCarina;  // mm: the volume's top this far above the carina
  double fovWidth = 0;    // mm: lateral (x) extent around the carina; 0 = the tree's
  bool vessels = false;   // aorta and pulmonary arteries at vesselHu beside the airways
  double vesselHu = 320;  // HU (contrast-enhanced: +250..+400)
  bool station7 = false;  // the lesion at IASLC station 7 (subcarinal), in mediastinal tissue
  int threads = 0;        // 0 = all cores; the volume does not depend on it
};

struct SyntheticCt {
  CtVolume ct;                   // the volume (int16 HU, identity direction)
  CenterlineGraph tree;          // the branches it contains (pruned), the ground truth
  Eigen::Vector3d tracheaPoint;  // a point on the trachea's axis inside the volume, mm
  Eigen::Vector3d lesionCenter;  // mm (when lesionRadius > 0)
  double lesionRadius = 0;       // mm
};

// The tree without branches deeper than `maxGeneration` (parents first).
CenterlineGraph pruneGenerations(const CenterlineGraph& tree, int maxGeneration);

// Wall thickness of a lumen of radius r under `options`, mm.
double syntheticWallThickness(double radius, const SyntheticCtOptions& options);

// Voxelizes the tree. Threads (model/base/parallel_tasks.h) split the volume
// into 64 slabs; the result does not depend on the thread count (every voxel
// is computed alone; noise is a hash of the voxel index).
SyntheticCt makeSyntheticCt(const CenterlineGraph& tree, const SyntheticCtOptions& options);

}  // namespace endoguide
