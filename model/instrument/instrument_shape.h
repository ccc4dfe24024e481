#pragma once
// One shape of the endoscope: its chain of rigid links in world coordinates.
// What the instrument model produces and the renderer draws.
#include <Eigen/Geometry>
#include <stdexcept>
#include <vector>

namespace endoguide {

// Part of the endoscope a link belongs to (Def. 1.4.15-1.4.16, Figure 1.18).
enum class LinkPart { Shaft, Sleeve1, Bending, Sleeve2 };

struct InstrumentShape {
  std::vector<Eigen::Isometry3d> worldFromLink;  // (n) link frames: z along the link, base at z = 0
  std::vector<double> length;                    // (n) link lengths, mm
  std::vector<double> diameter;                  // (n) link diameters, mm
  std::vector<LinkPart> part;                    // (n) which part each link is
  double energy = 0;                             // deformation energy (Def. 1.4.10), model units
  double bendingEnergy = 0;                      // alpha * sum kappa^2 (Def. 1.4.10, 1.4.14)
  double torsionEnergy = 0;                      // beta * sum tau^2 (Def. 1.4.10, 1.4.14)
  double minClearance = 0;  // min over links of -(sdf) - d/2 along the axis, mm

  int links() const { return int(worldFromLink.size()); }
  // Index of the first link of `p` (sleeve 1 is the needle's reference frame,
  // Section 1.4.2); std::logic_error if the shape has none (a catheter).
  int firstLink(LinkPart p) const {
    for (int i = 0; i < links(); ++i)
      if (part[i] == p) return i;
    throw std::logic_error("instrument shape without the part asked for (no bending section?)");
  }
  // Frame at the top of the last link (the tip, second sleeve's end).
  Eigen::Isometry3d worldFromTip() const {
    return worldFromLink.back() * Eigen::Translation3d(0, 0, length.back());
  }
};

}  // namespace endoguide
