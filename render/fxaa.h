#pragma once

#include <opencv2/core.hpp>

namespace endoguide {

// FXAA (after Lottes' FXAA 3.11 "console" variant) on the CPU, over a picture
// as read back (BGRA, gamma-encoded; row 0 the bottom one, as OpenGL's), into
// BGR of the same size. A pixel whose luma and its four diagonal neighbours'
// span less than the local contrast threshold (max(0.05, 0.125 x the
// brightest)) is copied bit for bit; the others are blended along the edge
// direction found from the diagonals (two or four bilinear taps, edges
// clamped). Each output pixel depends on the input only: the same bytes
// however it is run (pictures from 256 x 256 up in two halves on two threads
// where --threads allows). A pass on the CPU instead of two GL passes: in llvmpipe a
// full-screen pass costs ~40 instructions a pixel before its shader runs
// (rasterizing, the stencil); here the flat test is a few per pixel and only
// the few edge pixels are filtered.
void fxaaBgraToBgr(const cv::Mat& bgra, cv::Mat& bgr);
// The same from RGBA (as llvmpipe keeps an RGBA8 renderbuffer: read back without a conversion),
// into the same BGR bytes.
void fxaaRgbaToBgr(const cv::Mat& rgba, cv::Mat& bgr);

}  // namespace endoguide
