#include "model/base/text_format.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>

namespace endoguide {

std::string lowerExtension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return char(std::tolower(c)); });
  return ext;
}

std::string formatPoint(const Eigen::Vector3d& p) {
  char s[96];
  std::snprintf(s, sizeof s, "(%.1f, %.1f, %.1f)", p.x(), p.y(), p.z());
  return s;
}

}  // namespace endoguide
