#pragma once
// OpenGL's depth buffer as distances: the window depth d in [0, 1] that the
// projection of camera.h wrote, turned back into mm along the view axis.
#include <opencv2/core.hpp>

namespace endoguide {

// Distance along the view axis, mm, of window depth `d` for clip planes
// nearMm < farMm: perspective inverts z_ndc = (f + n - 2 f n / z) / (f - n)
// with d = (z_ndc + 1) / 2; orthographic is linear (z = n + d (f - n)).
// d >= 1 (the cleared far plane: nothing drawn) is +infinity.
float linearDepthMm(float d, double nearMm, double farMm, bool orthographic);

// linearDepthMm over a CV_32F image of window depths, in place.
void linearizeDepth(cv::Mat& depth, double nearMm, double farMm, bool orthographic);

}  // namespace endoguide
