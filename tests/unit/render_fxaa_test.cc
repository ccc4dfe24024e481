// The CPU FXAA (render/fxaa.h): against a plain float transcription of the
// shader it replaced, flat pixels bit for bit, the same under flips and
// transposition and on one thread or two, from RGBA as from BGRA, and what the renderer's tip
// views apply.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <random>

#include "model/base/parallel_tasks.h"
#include "render/fxaa.h"
#include "render/renderer.h"
#include "tests/unit/render_fixtures.h"

namespace endoguide {
namespace {

// Random filled polygons and circles over a smooth gradient, with a little noise: hard edges,
// flat regions and soft ones. BGRA, alpha 255.
cv::Mat testPicture(int w, int h, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> level(0, 255), px(0, std::max(w, h));
  cv::Mat bgr(h, w, CV_8UC3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      bgr.at<cv::Vec3b>(y, x) = cv::Vec3b(cv::saturate_cast<uchar>(60 + 100 * x / w),
                                          cv::saturate_cast<uchar>(40 + 120 * y / h), 90);
  for (int k = 0; k < 12; ++k) {
    const cv::Scalar c(level(rng), level(rng), level(rng));
    if (k % 2) {
      cv::circle(bgr, {px(rng) % w, px(rng) % h}, 3 + px(rng) % (w / 4), c, cv::FILLED, cv::LINE_8);
    } else {
      std::vector<cv::Point> poly;
      for (int v = 0; v < 3 + k % 3; ++v) poly.emplace_back(px(rng) % w, px(rng) % h);
      cv::fillPoly(bgr, std::vector<std::vector<cv::Point>>{poly}, c, cv::LINE_8);
    }
  }
  cv::Mat noise(h, w, CV_8UC3);
  cv::randu(noise, 0, 3);
  bgr += noise;
  cv::Mat bgra;
  cv::cvtColor(bgr, bgra, cv::COLOR_BGR2BGRA);
  return bgra;
}

// The GLSL FXAA the renderer ran before (two passes on llvmpipe), in doubles: luma from the
// 8-bit luma of each pixel, bilinear taps with exact weights. `flat` marks the pixels it copies.
cv::Mat referenceFxaa(const cv::Mat& bgra, cv::Mat& flat) {
  const int w = bgra.cols, h = bgra.rows;
  cv::Mat gray;
  cv::cvtColor(bgra, gray, cv::COLOR_BGRA2GRAY);
  auto L = [&](int x, int y) {
    return gray.at<uchar>(std::clamp(y, 0, h - 1), std::clamp(x, 0, w - 1)) / 255.0;
  };
  auto texel = [&](int x, int y, int c) {
    return double(bgra.at<cv::Vec4b>(std::clamp(y, 0, h - 1), std::clamp(x, 0, w - 1))[c]);
  };
  auto tap = [&](double x, double y, int c) {
    const double x0 = std::floor(x), y0 = std::floor(y), fx = x - x0, fy = y - y0;
    const int ix = int(x0), iy = int(y0);
    const double top = texel(ix, iy, c) * (1 - fx) + texel(ix + 1, iy, c) * fx;
    const double bottom = texel(ix, iy + 1, c) * (1 - fx) + texel(ix + 1, iy + 1, c) * fx;
    return top * (1 - fy) + bottom * fy;
  };
  cv::Mat out;
  cv::cvtColor(bgra, out, cv::COLOR_BGRA2BGR);
  flat = cv::Mat(h, w, CV_8U, cv::Scalar(0));
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      // Image row y + 1 is north (OpenGL's y up).
      const double m = L(x, y), nw = L(x - 1, y + 1), ne = L(x + 1, y + 1), sw = L(x - 1, y - 1),
                   se = L(x + 1, y - 1);
      const double lo = std::min({m, nw, ne, sw, se}), hi = std::max({m, nw, ne, sw, se});
      // hi - lo < max(0.05, 0.125 hi) in whole levels (doubles would round the equality).
      const long range = std::lround(255 * (hi - lo)), top = std::lround(255 * hi);
      if (8 * range < std::max(102L, top)) {
        flat.at<uchar>(y, x) = 1;
        continue;
      }
      double dx = (sw + se) - (nw + ne), dy = (nw + sw) - (ne + se);
      const double reduce = std::max(0.03125 * (nw + ne + sw + se), 1.0 / 128);
      const double s = 1 / (std::min(std::abs(dx), std::abs(dy)) + reduce);
      dx = std::clamp(dx * s, -8.0, 8.0), dy = std::clamp(dy * s, -8.0, 8.0);
      double a[3], b[3];
      for (int c = 0; c < 3; ++c) {
        a[c] = 0.5 * (tap(x - dx / 6, y - dy / 6, c) + tap(x + dx / 6, y + dy / 6, c));
        b[c] =
            0.5 * a[c] + 0.25 * (tap(x - dx / 2, y - dy / 2, c) + tap(x + dx / 2, y + dy / 2, c));
      }
      const double lb = (0.114 * b[0] + 0.587 * b[1] + 0.299 * b[2]) / 255;
      const double* pick = lb < lo || lb > hi ? a : b;
      for (int c = 0; c < 3; ++c)
        out.at<cv::Vec3b>(y, x)[c] = cv::saturate_cast<uchar>(std::lround(pick[c]));
    }
  return out;
}

// The fraction of pixels of `a` and `b` more than `levels` apart in some channel.
double fractionApart(const cv::Mat& a, const cv::Mat& b, int levels) {
  cv::Mat d;
  cv::absdiff(a, b, d);
  cv::Mat worst = d.reshape(1, int(d.total()));
  cv::reduce(worst, worst, 1, cv::REDUCE_MAX);
  return cv::countNonZero(worst > levels) / double(d.total());
}

TEST(RenderFxaa, MatchesTheShaderItReplacedAndCopiesFlatPixels) {
  for (unsigned seed = 1; seed <= 6; ++seed) {
    const int w = 64 + 37 * int(seed), h = 48 + 23 * int(seed);
    const cv::Mat in = testPicture(w, h, seed);
    cv::Mat out, flat, plain;
    fxaaBgraToBgr(in, out);
    const cv::Mat ref = referenceFxaa(in, flat);
    cv::cvtColor(in, plain, cv::COLOR_BGRA2BGR);
    ASSERT_EQ(out.size(), in.size());
    ASSERT_EQ(out.type(), CV_8UC3);
    // Flat pixels (by the reference's own test) are copied.
    cv::Mat d;
    cv::absdiff(out, plain, d);
    cv::Mat changed = d.reshape(1, int(d.total()));
    cv::reduce(changed, changed, 1, cv::REDUCE_MAX);
    changed = changed.reshape(1, h);
    EXPECT_EQ(cv::countNonZero(changed & (flat > 0)), 0) << "seed " << seed;
    ASSERT_GT(cv::countNonZero(flat == 0), w * h / 100) << "the picture should have edges";
    ASSERT_GT(cv::countNonZero(changed), w * h / 200) << "FXAA should change edges";
    // Edge pixels: the shader's result within the 8-bit weights' rounding (a level or two);
    // a pixel whose blended luma sits on the neighbourhood's bounds may take the other blend.
    EXPECT_LT(fractionApart(out, ref, 2), 0.001) << "seed " << seed;
  }
}

TEST(RenderFxaa, SameUnderFlipsAndTransposition) {
  const cv::Mat in = testPicture(150, 110, 7);
  cv::Mat out, plain;
  fxaaBgraToBgr(in, out);
  cv::cvtColor(in, plain, cv::COLOR_BGRA2BGR);
  ASSERT_GT(fractionApart(out, plain, 2), 0.005) << "the picture should have edges to smooth";
  for (int flip : {0, 1, -1, 2}) {  // rows, columns, both; 2: transposed
    cv::Mat t, tOut, back;
    if (flip == 2)
      cv::transpose(in, t);
    else
      cv::flip(in, t, flip);
    fxaaBgraToBgr(t, tOut);
    if (flip == 2)
      cv::transpose(tOut, back);
    else
      cv::flip(tOut, back, flip);
    // The taps mirror exactly; their 8-bit weights round a level either way (and a blended
    // luma on the neighbourhood's bounds may take the other blend).
    EXPECT_LT(fractionApart(back, out, 2), 0.0005) << "flip " << flip;
  }
}

TEST(RenderFxaa, SameBytesOnOneThreadAndTwo) {
  const cv::Mat in = testPicture(320, 300, 11);  // large enough for the second thread
  cv::Mat one, two;
  setDefaultThreads(1);
  fxaaBgraToBgr(in, one);
  setDefaultThreads(2);
  fxaaBgraToBgr(in, two);
  setDefaultThreads(0);
  EXPECT_EQ(cv::norm(one, two, cv::NORM_INF), 0);
  cv::Mat plain;
  cv::cvtColor(in, plain, cv::COLOR_BGRA2BGR);
  // Both halves filtered: edges changed above and below the middle row.
  EXPECT_GT(cv::norm(two.rowRange(0, 150), plain.rowRange(0, 150), cv::NORM_L1), 0);
  EXPECT_GT(cv::norm(two.rowRange(150, 300), plain.rowRange(150, 300), cv::NORM_L1), 0);
}

// The renderer reads RGBA back (llvmpipe's own order: no conversion): the same BGR bytes as from
// the picture in BGRA, on one thread and two.
TEST(RenderFxaa, RgbaGivesTheBytesOfBgra) {
  for (const unsigned seed : {3u, 11u, 29u}) {
    const cv::Mat bgra = testPicture(seed == 11 ? 320 : 97, seed == 11 ? 300 : 61, seed);
    cv::Mat rgba, fromBgra, fromRgba;
    cv::cvtColor(bgra, rgba, cv::COLOR_BGRA2RGBA);
    for (const int threads : {1, 2}) {
      setDefaultThreads(threads);
      fxaaBgraToBgr(bgra, fromBgra);
      fxaaRgbaToBgr(rgba, fromRgba);
      ASSERT_EQ(fromRgba.size(), fromBgra.size());
      EXPECT_EQ(cv::norm(fromRgba, fromBgra, cv::NORM_INF), 0) << "seed " << seed;
    }
    setDefaultThreads(0);
    cv::Mat plain;
    cv::cvtColor(bgra, plain, cv::COLOR_BGRA2BGR);
    EXPECT_GT(cv::norm(fromRgba, plain, cv::NORM_L1), 0) << "edges filtered, seed " << seed;
  }
}

TEST(RenderFxaa, ConstantAndLowContrastPicturesAreCopied) {
  cv::Mat in(40, 50, CV_8UC4, cv::Scalar(30, 80, 200, 255)), out, plain;
  fxaaBgraToBgr(in, out);
  cv::cvtColor(in, plain, cv::COLOR_BGRA2BGR);
  EXPECT_EQ(cv::norm(out, plain, cv::NORM_INF), 0);
  cv::Mat noise(40, 50, CV_8UC4);
  cv::randu(noise, 0, 11);  // luma range under 0.05 (12.75 levels) everywhere
  in += noise;
  fxaaBgraToBgr(in, out);
  cv::cvtColor(in, plain, cv::COLOR_BGRA2BGR);
  EXPECT_EQ(cv::norm(out, plain, cv::NORM_INF), 0);
  cv::Mat one(1, 1, CV_8UC4, cv::Scalar(1, 2, 3, 255));
  fxaaBgraToBgr(one, out);
  EXPECT_EQ(out.at<cv::Vec3b>(0, 0), cv::Vec3b(1, 2, 3));
}

// The tip view's anti-aliasing is this filter on the picture drawn without it.
TEST(RenderFxaa, IsWhatTheTipViewApplies) {
  const Airway& a = test::realTree();
  const RenderAirway ra(a);
  Renderer r(192, 160);
  Scene s;
  s.airway = &ra;
  const Branch& t = a.centerline.branches[0];
  Camera cam;
  cam.fovDeg = 120;
  const Eigen::Vector3d z = t.direction(), x = z.unitOrthogonal();
  cam.worldFromCamera.linear() << x, z.cross(x), z;
  cam.worldFromCamera.translation() = t.points.front() + 0.8 * t.length() * z;
  ViewStyle style = tipViewStyle(), off = style;
  ASSERT_TRUE(style.fxaa);
  off.fxaa = false;
  cam.distortion = 0;  // the filter runs before the lens distortion
  cv::Mat bgra, expected;
  cv::cvtColor(r.render(s, cam, off).color, bgra, cv::COLOR_BGR2BGRA);
  fxaaBgraToBgr(bgra, expected);
  const cv::Mat got = r.render(s, cam, style).color;
  EXPECT_EQ(cv::norm(got, expected, cv::NORM_INF), 0);
  cv::Mat plain;
  cv::cvtColor(bgra, plain, cv::COLOR_BGRA2BGR);
  EXPECT_GT(cv::norm(got, plain, cv::NORM_L1), 0) << "the view has edges to smooth";
}

}  // namespace
}  // namespace endoguide
