#pragma once
// Branch tables (CSV), recognized by their header line:
//  - the Schmidt et al. (2004) tree:
//    id,predID,succID,generation,length,volume,lobe,segment,x1,y1,z1,x2,y2,z2
//    (parent = the branch whose succID is this predID; radius = sqrt(volume / (pi length)));
//  - the simple format: id,parent,radius_mm,x1,y1,z1,x2,y2,z2 (parent -1 for the root).
#include <string>

#include "model/anatomy/centerline.h"

namespace endoguide {

// Reads a branch table into a centerline graph (root first, parents before
// children), every coordinate and radius multiplied by `scale`. Throws
// InputError naming the file and line for anything malformed.
CenterlineGraph readBranchTable(const std::string& path, double scale = 1.0);

// True if the file's first line is a header this reader knows.
bool isBranchTable(const std::string& path);

}  // namespace endoguide
