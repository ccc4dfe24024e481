#pragma once
// The airway above the source's top cut, up to the reference point r behind
// the vocal cords (Section 3.2.3, Eq. 3.1). No chest CT shows r: the trachea
// is continued along its own axis (fitted over the top of what the source
// shows) with its measured radius, to r at a stated distance above the main
// carina along the trachea. A model assumption, which the outputs name.
//
// Default distance: 120 mm, the adult vocal cords to carina distance
// measured by fibreoptic bronchoscopy (12.6 cm, SD 1.4, in 130 adults: Chan
// et al., Br J Anaesth 2006;97:489-95; 12.7 cm, SD 1.6, in 150 adults:
// Pang et al., Anaesth Intensive Care 2010;38:1029-33), rounded down by
// about half a standard deviation so that r is never assumed above the cords.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>

#include "model/anatomy/centerline.h"
#include "model/geometry/sdf_grid.h"
#include "model/geometry/triangle_mesh.h"

namespace endoguide {

inline constexpr double kReferenceAboveCarinaMm = 120;  // default distance r -> main carina, mm

struct ProximalExtension {
  Eigen::Vector3d cut = Eigen::Vector3d::Zero();  // the source's top: the root's first point, mm
  Eigen::Vector3d reference = Eigen::Vector3d::Zero();  // the reference point r, mm
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();      // unit, from the cut toward r
  double radius = 0;                                    // lumen radius of the added tube, mm
  double lengthMm = 0;                                  // |reference - cut|, mm; 0 = nothing added
  double sourceTracheaMm = 0;                           // trachea length the source shows, mm
};

// The least lumen beyond r before the tube's flat end, mm. The end lies
// max(this, radius + 2) beyond r (capBeyond in the .cc), so that r is as deep
// in the lumen as the trachea is wide and a scope's first link fits at r.
inline constexpr double kCapBeyondReferenceMm = 2;
// The tube starts this far below the cut, inside the source's lumen, so the
// cut face is open lumen (the source's closed top is overridden), mm.
inline constexpr double kOverlapMm = 3;

// What a graph whose root is the trachea ending in the main carina lacks
// below `referenceAboveCarinaMm` (path length along the trachea): the axis
// fitted (principal direction) over the root's top 25 mm, the radius the
// median over 5-30 mm below the cut (the cut's closed face shrinks the
// topmost radii). Nothing (lengthMm = 0) without a carina or when the source
// reaches r to within 1 mm.
ProximalExtension planProximalExtension(const CenterlineGraph& graph,
                                        double referenceAboveCarinaMm);

// The root branch starts at r: points every <= 5 mm from r down to the cut.
void extendCenterline(const ProximalExtension& e, CenterlineGraph& graph);

// Signed distance to the extension's tube (flat ends: kOverlapMm below the
// cut, max(kCapBeyondReferenceMm, radius + 2) beyond r), mm, negative inside; exact.
double extensionDistance(const ProximalExtension& e, const Eigen::Vector3d& p);

// The box extendSdf writes the tube into, on a grid of `spacing` and `band`
// (mm); empty when nothing is added. A grid made to cover it up front
// (makeGrid's `also`) is not copied by extendSdf.
Eigen::AlignedBox3d extensionBox(const ProximalExtension& e, double spacing, float band);

// The grid grown (on its own lattice, growGrid) to hold the tube, which joins
// the lumen (union: the minimum of the two distances).
void extendSdf(const ProximalExtension& e, SdfGrid& sdf);

// A surface of the source (a mesh whose cut is capped): drops its triangles
// inside the tube (the cap over the cut) and adds the tube's wall from the
// cut to its flat end at r, normals out of the lumen.
void extendSurface(const ProximalExtension& e, TriangleMesh& surface);

// "trachea extended 57 mm above the CT to the reference point (model
// assumption)", `kind` naming the source; "" when nothing was added.
std::string proximalExtensionNote(const ProximalExtension& e, const std::string& kind);

}  // namespace endoguide
