#pragma once
// Small text helpers shared by readers and reports.
#include <Eigen/Core>
#include <string>

namespace endoguide {

// A file name's extension in lower case, with the dot (".stl"), or "".
std::string lowerExtension(const std::string& path);

// "(x, y, z)" with one decimal, for messages and summaries (mm).
std::string formatPoint(const Eigen::Vector3d& p);

}  // namespace endoguide
