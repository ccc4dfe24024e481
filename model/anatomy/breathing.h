#pragma once
// Breathing (Section 3.4): the airway tree at another state of the breathing
// cycle, for planning on an ensemble of anatomies (planning/breathing.h).
//
// The model (isotropic inflation):
// - Lengths: as the lung inflates every airway segment elongates along its
//   own axis while the branching angles stay (Wood's CT study of four dog
//   lungs, the dissertation's [68], quoted in Section 3.4: the mean angle
//   changed by 0-4 deg). Airway length and diameter grow about as the cube
//   root of the lung volume (Hughes, Hoppin, Mead, J Appl Physiol
//   1972;32:25-35, excised lungs): one factor s for every branch below the
//   trachea, lengths and radii alike.
// - Cross-sections: rounder in inspiration, flatter (elliptic) in
//   expiration ([68]). A capsule union has round sections: its radius stands
//   for the section's smaller half-axis (what limits a scope), scaled by s.
// - The trachea (generation 0, with the proximal extension up to r) and the
//   main carina are held: the carina is the protocol's registration landmark
//   (Section 3.2.3: "the landmark and target move in sync"), so the
//   ensemble is seen in the frame the operator registers in, and the
//   insertion depth l from the carina touch means the same depth along the
//   scope in every state.
// So a branch's polyline is scaled by s about its start, and starts where
// its (deformed) parent ends; its direction is kept. Branch ids, parents,
// generations, labels and point counts are kept. A capsule-union lumen is
// rebuilt from the deformed graph; a lumen known only as an SDF (a mesh's, a
// CT's) is warped along (deformSdf).
//
// State b in [0, 1]: 0 full expiration, 1 full inspiration; branch lengths
// relative to full expiration 1 + amplitude * b. Tidal breathing near FRC
// (0.5 l on about 3 l) changes the lung volume by about 17 %: lengths by
// (1.17)^(1/3) - 1, about 5 %; an inspiration CT at total lung capacity
// (about 6 l) against a procedure near FRC: about 26 %.
#include <Eigen/Core>
#include <vector>

#include "model/anatomy/centerline.h"
#include "model/geometry/sdf_grid.h"

namespace endoguide {

// Branch lengths at state b relative to full expiration: 1 + amplitude * b.
double breathingLength(double amplitude, double state);

// The factor that takes the anatomy from state `from` to state `to`:
// breathingLength(amplitude, to) / breathingLength(amplitude, from).
double breathingScale(double amplitude, double from, double to);

// What a deformation did to every branch: x -> to + scale * (x - from) on
// branch i's polyline (the root: the identity).
struct CenterlineDeformation {
  std::vector<Eigen::Vector3d> from, to;  // (branches) each branch's start before and after, mm
  std::vector<double> scale;              // (branches) length and radius factor (1: the root)
};

// The deformation that scales every branch below the root by `scale` (> 0).
CenterlineDeformation breathingDeformation(const CenterlineGraph& graph, double scale);

// The graph under `d` (points and radii; everything else kept).
CenterlineGraph deformCenterline(const CenterlineGraph& graph, const CenterlineDeformation& d);

// Where a point near the airway goes (a target behind the wall moves with the
// tissue): with the graph's nearest centerline point c (radius r) and its
// branch's factor s, p moves by c's displacement plus the wall's radial move
// (s - 1) r along p - c. Points of the root (or s = 1) stay.
Eigen::Vector3d breathingDisplacement(const CenterlineGraph& graph, const CenterlineDeformation& d,
                                      const Eigen::Vector3d& p);

// The lumen SDF of a source that has no capsule model (a mesh's, a CT's) under the deformation
// that scales every branch of `graph` below the root by `scale`: a smooth backward warp. Each
// voxel x of a grid covering the old grid and the deformed tree (same spacing and band) takes
// sdf(x0), x0 = x + u(x), where u is the displacement that takes the deformed graph back (scale
// 1 / scale: breathingDisplacement, so the wall keeps its distance from each point), sampled
// every `nodeMm` and interpolated trilinearly. `threads` as parallelTasks.
SdfGrid deformSdf(const SdfGrid& sdf, const CenterlineGraph& graph, double scale,
                  double nodeMm = 2.0, int threads = 0);

// A route of `graph` (routeToBranch, routeToPoint) under `d`: each point and radius by the map
// of the branch it lies on, so the full branches' points are the deformed graph's exactly.
Route deformRoute(const CenterlineGraph& graph, const Route& route, const CenterlineDeformation& d);

}  // namespace endoguide
