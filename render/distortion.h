#pragma once
// Barrel distortion of a bronchoscope's wide-angle optics, applied to a
// rendered pinhole image: a ray at angle theta from the axis lands at image
// radius rho with theta(rho) = (1 - k) atan(rho tan(theta_max)) + k rho theta_max
// (rho = 1 at the image corners, theta_max = half the diagonal field of
// view): k = 0 is the pinhole, k = 1 the equidistant (f-theta) lens.
#include <opencv2/core.hpp>

#include "render/camera.h"

namespace endoguide {

// The distorted picture (same size); `nearest` for depth images.
cv::Mat applyDistortion(const cv::Mat& pinhole, const Camera& camera, bool nearest);

}  // namespace endoguide
