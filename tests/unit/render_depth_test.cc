// Depth linearisation inverts the projection: a point at distance z along the
// view axis, projected by camera.h's matrices to a window depth, reads back as z.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "render/camera.h"
#include "render/depth_buffer.h"

namespace endoguide {
namespace {

// Window depth in [0, 1] of a world point (glDepthRange 0..1).
double windowDepth(const Camera& camera, const Eigen::Vector3d& world) {
  const Eigen::Vector4f clip =
      projectionMatrix(camera, 64, 48) * viewMatrix(camera) *
      Eigen::Vector4f(float(world.x()), float(world.y()), float(world.z()), 1);
  return 0.5 * (double(clip.z()) / double(clip.w()) + 1);
}

TEST(RenderDepth, LinearDepthInvertsTheProjection) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> unit(0, 1);
  for (bool ortho : {false, true}) {
    for (int trial = 0; trial < 200; ++trial) {
      Camera camera;
      camera.nearMm = 0.1 + 5 * unit(rng);
      camera.farMm = camera.nearMm + 10 + 800 * unit(rng);
      camera.orthoHeight = ortho ? 50 + 100 * unit(rng) : 0;
      camera.worldFromCamera =
          Eigen::Translation3d(Eigen::Vector3d(unit(rng), unit(rng), unit(rng)) * 100) *
          Eigen::AngleAxisd(6.28 * unit(rng),
                            Eigen::Vector3d(unit(rng), unit(rng), 1).normalized());
      const double z = camera.nearMm + (camera.farMm - camera.nearMm) * unit(rng);
      const Eigen::Vector3d lateral(unit(rng) - 0.5, unit(rng) - 0.5, 0);
      const Eigen::Vector3d world = camera.worldFromCamera * (Eigen::Vector3d(0, 0, z) + lateral);
      const double d = windowDepth(camera, world);
      ASSERT_GE(d, 0.0);
      ASSERT_LE(d, 1.0);
      // The window depth is float: relative error grows like z^2 / (n f) for perspective.
      const double tolerance = ortho ? 1e-5 * camera.farMm
                                     : 1e-5 * z * z * camera.farMm / (camera.nearMm * camera.farMm);
      EXPECT_NEAR(linearDepthMm(float(d), camera.nearMm, camera.farMm, ortho), z,
                  std::max(tolerance, 1e-4))
          << (ortho ? "ortho" : "perspective") << " n " << camera.nearMm << " f " << camera.farMm;
    }
  }
}

TEST(RenderDepth, FarPlaneIsInfinityAndImagesMatchPixels) {
  EXPECT_TRUE(std::isinf(linearDepthMm(1.0f, 0.5, 600, false)));
  EXPECT_TRUE(std::isinf(linearDepthMm(1.0f, 0.5, 600, true)));
  EXPECT_NEAR(linearDepthMm(0.0f, 0.5, 600, false), 0.5, 1e-6);
  EXPECT_NEAR(linearDepthMm(0.0f, 0.5, 600, true), 0.5, 1e-6);
  cv::Mat depth(3, 4, CV_32F);
  for (int i = 0; i < 12; ++i) depth.at<float>(i / 4, i % 4) = float(i) / 11;
  cv::Mat linear = depth.clone();
  linearizeDepth(linear, 1, 100, false);
  for (int i = 0; i < 12; ++i)
    EXPECT_EQ(linear.at<float>(i / 4, i % 4),
              linearDepthMm(depth.at<float>(i / 4, i % 4), 1, 100, false));
}

}  // namespace
}  // namespace endoguide
