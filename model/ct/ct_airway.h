#pragma once
// The Airway of a CT (Algorithm 3.1, step 1): trachea seed, lumen
// segmentation (model/ct/ct_segmentation.h), SDF from the mask (exact EDT,
// model/ct/ct_distance.h), surface (flying edges, windowed-sinc smoothing,
// quadric decimation), centerline graph (extractCenterline) and landmarks.
#include <optional>

#include "model/anatomy/airway.h"
#include "model/ct/ct_plausibility.h"
#include "model/ct/ct_segmentation.h"
#include "model/ct/ct_volume.h"

namespace endoguide {

struct CtAirwayOptions {
  std::optional<Eigen::Vector3d> seed;  // trachea seed, mm; found automatically if empty
  SegmentationOptions segmentation;     // region growing
  AirwayOptions airway;                 // sdfSpacing 0 = the CT's finest voxel spacing
  bool smoothSdf = true;                // light [1 2 1]/4 smoothing of the mask's SDF
  int smoothIterations = 15;            // windowed-sinc surface smoothing; 0 = none
  double decimation = 0.5;              // fraction of triangles removed (quadric decimation)
  long maxTriangles = 1'500'000;        // more are removed if the surface still has more
};

struct CtAirway {
  Airway airway;             // the full Airway (world frame LPS, mm)
  Eigen::Vector3d seed;      // the trachea seed used, mm
  bool seedFound = false;    // true if it was found automatically
  double thresholdHu = 0;    // kept region-growing threshold, HU
  bool leakStopped = false;  // a leak was detected and stopped
  std::int64_t voxels = 0;   // lumen voxels of the mask
  AirwayChecks checks;       // only airways are airways: what the tree passed
  double segmentMs = 0, sdfMs = 0, surfaceMs = 0, centerlineMs = 0;  // stage wall times, ms
};

// InputError (naming what is missing, model/ct/ct_plausibility.h) for a CT
// that shows no airway tree.
CtAirway airwayFromCt(const CtVolume& ct, const CtAirwayOptions& options = {});

// The Airway of a CT file or DICOM directory (the scenario anatomy source
// "ct"); `seed` (mm) overrides the automatic trachea seed.
Airway loadCtAnatomy(const std::string& path, const std::optional<Eigen::Vector3d>& seed,
                     const AirwayOptions& options);

// Windowed-sinc smoothing (`iterations`, 0 = none) then quadric decimation
// removing `reduction` of the triangles (VTK).
TriangleMesh smoothAndDecimate(const TriangleMesh& mesh, int iterations, double reduction);

}  // namespace endoguide
