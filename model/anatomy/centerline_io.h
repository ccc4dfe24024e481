#pragma once
// Centerline graph export: CSV in the simple branch-table format
// (id,parent,radius_mm,x1,y1,z1,x2,y2,z2; one row per branch, end points and
// mean radius; readable back by readBranchTable) or VTP polylines with a
// radius and branch id per point.
#include <string>

#include "model/anatomy/centerline.h"

namespace endoguide {

void writeCenterline(const CenterlineGraph& graph, const std::string& path);

}  // namespace endoguide
