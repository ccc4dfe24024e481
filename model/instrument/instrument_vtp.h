#pragma once
// Instrument shapes as VTK PolyData (.vtp): one line cell per link (its
// centerline), cell data "shape" (index, 0 = lowest energy), "link",
// "part" (0 shaft, 1 sleeve1, 2 bending, 3 sleeve2), "diameter_mm", "energy".
// Written atomically.
#include <string>
#include <vector>

#include "model/instrument/instrument_shape.h"

namespace endoguide {

void writeShapesVtp(const std::vector<InstrumentShape>& shapes, const std::string& path);

}  // namespace endoguide
