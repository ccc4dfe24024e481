#pragma once
// The Airway: everything the instrument model and the renderer need to know
// of the patient. Built once, then constant (`const Airway&` everywhere).
#include <functional>
#include <optional>
#include <string>

#include "model/anatomy/centerline.h"
#include "model/anatomy/landmarks.h"
#include "model/anatomy/proximal_extension.h"
#include "model/geometry/sdf_grid.h"
#include "model/geometry/triangle_mesh.h"

namespace endoguide {

struct Airway {
  std::string source;          // where it came from (file or phantom name)
  SdfGrid sdf;                 // lumen SDF, mm, negative inside
  CenterlineGraph centerline;  // branches, root = trachea
  Landmarks landmarks;         // entry r, trachea axis, carina, ridge, main bronchi
  TriangleMesh surface;        // lumen wall for rendering, mm
  ProximalExtension proximal;  // airway added above the source's top cut up to r (length 0: none)
  std::string proximalNote;    // that, in words for the outputs ("" when nothing was added)
  double buildMs = 0;          // wall time to build, ms
  // The SDF's bytes the build checked against the memory budget (chooseSpacing's
  // estimate); 0: not estimated (sdfBytesBound of its dims applies).
  double sdfBudgetBytes = 0;
  // The anatomy cache's whole key of this Airway (model/scenario/anatomy_cache.h; cachedAirway
  // sets it on a hit and a build), "" if it did not come through the cache: what is derived
  // from the Airway can be cached under it too (render/render_cache.h).
  std::string cacheKey;
};

struct AirwayOptions {
  double sdfSpacing = 0;                 // mm; 0 picks it from the anatomy's size
  float band = 8.0f;                     // mm; |sdf| exact up to this (> the widest scope's radius)
  std::optional<Eigen::Vector3d> entry;  // overrides the entry point r, mm
  bool buildSurface = true;              // false skips the mesh (simulation only)
  long maxVoxels = 400'000'000;          // coarsens the spacing beyond this
  // r this far above the main carina along the trachea (model/anatomy/
  // proximal_extension.h), mm; 0 = no proximal extension. Ignored when
  // `entry` is given: that is r as the user states it.
  double referenceAboveCarinaMm = kReferenceAboveCarinaMm;
  std::string sourceKind = "model";  // what the source is, for the note ("CT", "mesh", "tree")
};

// Lumen = union of capsules around every centerline segment (rounded joints).
Airway airwayFromCenterline(CenterlineGraph graph, const std::string& source,
                            const AirwayOptions& options);

// Finishes an Airway whose SDF (and, if not empty, surface) is known: the
// proximal extension up to r (SDF, centerline, a given surface patched), the
// landmarks, and the surface from the SDF if none is given.
Airway finishAirway(SdfGrid sdf, CenterlineGraph graph, TriangleMesh surface,
                    const std::string& source, const AirwayOptions& options);

// The spacing an SDF over `extent` mm gets: `requested` if > 0, else
// `preferred`, coarsened until the grid has at most `maxVoxels` voxels.
// InputError naming `source` and sdf_spacing_mm when the grid would exceed
// kMaxSdfVoxels or the memory budget: `sdfBytes(spacing)` (the bricks the
// anatomy can give values), else sdfBytesBound (every brick). `checkedBytes`:
// the bytes checked, if not null.
double chooseSpacing(const Eigen::Vector3d& extent, double requested, double preferred,
                     long maxVoxels, const std::string& source,
                     const std::function<double(double)>& sdfBytes = {},
                     double* checkedBytes = nullptr);

constexpr double kMaxSdfVoxels = 2147483648.0;  // 2^31, as for CT volumes

// Bytes of a bricked SDF (model/geometry/sdf_grid.h) of `dims` voxels per axis
// whose bricks all hold values (the most it can need): 2 KiB a value brick and
// the brick table.
double sdfBytesBound(const Eigen::Vector3d& dims);
// The same for `valueBricks` value bricks of `bricks`.
double sdfBrickBytes(double valueBricks, double bricks);

}  // namespace endoguide
