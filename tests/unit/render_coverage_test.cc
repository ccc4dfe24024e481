// Nothing missing in tip views (issue 13): hundreds of random poses along
// routes (in the lumen, pressed against the wall, pushed into it) in the
// real tree, a real-sized mesh airway and a CT airway. The clear colour is
// pure green, which the tissue shading never produces: no pixel may show it.
// Portal culling must draw what the whole mesh draws (llvmpipe tolerance:
// grey differences above 12 levels on at most 0.1% of a frame's pixels; the
// same triangles rasterize the same, only depth ties among hidden walls differ).
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "model/anatomy/branch_table.h"
#include "model/anatomy/mesh_airway.h"
#include "model/ct/ct_airway.h"
#include "model/ct/synthetic_ct.h"
#include "render/lumen_camera.h"
#include "render/renderer.h"
#include "tests/unit/render_fixtures.h"

namespace endoguide {
namespace {

constexpr int kSize = 160;  // pixels: slivers of a pixel still count

ViewStyle greenBackground() {
  ViewStyle s = tipViewStyle();
  s.background = Eigen::Vector3f(0, 1, 0);
  return s;
}

int backgroundPixels(const cv::Mat& bgr) {
  cv::Mat mask;
  cv::inRange(bgr, cv::Scalar(0, 255, 0), cv::Scalar(0, 255, 0), mask);
  return cv::countNonZero(mask);
}

// Point, unit tangent and radius at arc length s along the route.
void alongRoute(const Route& r, double s, Eigen::Vector3d* p, Eigen::Vector3d* t, double* radius) {
  for (std::size_t i = 0; i + 1 < r.points.size(); ++i) {
    const double len = (r.points[i + 1] - r.points[i]).norm();
    if (s <= len || i + 2 == r.points.size()) {
      const double f = len > 0 ? std::clamp(s / len, 0.0, 1.0) : 0.0;
      *p = r.points[i] + f * (r.points[i + 1] - r.points[i]);
      *t = (r.points[i + 1] - r.points[i]).normalized();
      *radius = r.radii[i] + f * (r.radii[i + 1] - r.radii[i]);
      return;
    }
    s -= len;
  }
}

Camera cameraAt(const Eigen::Vector3d& p, const Eigen::Vector3d& dir, double rollRad) {
  Camera c;
  c.fovDeg = 120;
  const Eigen::Vector3d z = dir.normalized(), x0 = defaultUp(z);
  const Eigen::Vector3d x = Eigen::AngleAxisd(rollRad, z) * x0;
  c.worldFromCamera.linear() << x, z.cross(x), z;
  c.worldFromCamera.translation() = p;
  return c;
}

// `count` poses in branches of generation <= maxGeneration and radius >= 1 mm;
// every third pressed against the wall or up to 40% of the radius into it.
std::vector<Camera> randomPoses(const Airway& a, int count, int maxGeneration, unsigned seed,
                                std::vector<bool>* onWall) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<int> branches;
  for (int b = 0; b < int(a.centerline.branches.size()); ++b) {
    const Branch& br = a.centerline.branches[b];
    if (br.generation <= maxGeneration && br.radii.back() >= 1.0) branches.push_back(b);
  }
  std::vector<Camera> cams;
  onWall->clear();
  while (int(cams.size()) < count) {
    const Route r = routeToBranch(a.centerline, branches[rng() % branches.size()]);
    Eigen::Vector3d p = r.points.front(), t = Eigen::Vector3d::UnitZ();
    double radius = r.radii.front();
    // A scope's tip is at least 15 mm past the entry (above it there is no anatomy).
    alongRoute(r, 15 + u(rng) * (r.length() - 15), &p, &t, &radius);
    const double spin = 2 * M_PI * u(rng);
    const Eigen::Vector3d side = Eigen::AngleAxisd(spin, t) * t.unitOrthogonal();
    const bool wall = cams.size() % 3 == 2;
    const double offset = radius * (wall ? 0.9 + 0.5 * u(rng) : 0.6 * u(rng));
    const double tilt = (wall ? 20 + 50 * u(rng) : 45 * u(rng)) * M_PI / 180;
    const Eigen::Vector3d dir = std::cos(tilt) * t + std::sin(tilt) * side;
    cams.push_back(cameraAt(p + offset * side, dir, 2 * M_PI * u(rng)));
    onWall->push_back(wall);
  }
  return cams;
}

struct Coverage {
  int poses = 0, posesWithBackground = 0, worstBackground = 0, pulledBack = 0;
  double worstCullingDiff = 0;  // fraction of pixels
};

Coverage checkCoverage(const Airway& a, const RenderAirway& ra, int count, int maxGeneration,
                       unsigned seed) {
  Renderer r(kSize, kSize);
  Scene s;
  s.airway = &ra;
  std::vector<bool> wall;
  const std::vector<Camera> cams = randomPoses(a, count, maxGeneration, seed, &wall);
  Coverage c;
  for (std::size_t k = 0; k < cams.size(); ++k) {
    r.culling = true;
    const RenderedImage culled = r.render(s, cams[k], greenBackground());
    r.culling = false;
    const RenderedImage full = r.render(s, cams[k], greenBackground());
    const int bg = std::max(backgroundPixels(culled.color), backgroundPixels(full.color));
    ++c.poses;
    c.pulledBack += culled.pulledBackMm > 0;
    if (bg > 0) ++c.posesWithBackground;
    c.worstBackground = std::max(c.worstBackground, bg);
    cv::Mat g1, g2, diff;
    cv::cvtColor(culled.color, g1, cv::COLOR_BGR2GRAY);
    cv::cvtColor(full.color, g2, cv::COLOR_BGR2GRAY);
    cv::absdiff(g1, g2, diff);
    c.worstCullingDiff =
        std::max(c.worstCullingDiff, cv::countNonZero(diff > 12) / double(diff.total()));
    if (bg > 0 || cv::countNonZero(diff > 12) > 0.001 * diff.total()) {
      const std::string name = "/tmp/render_coverage_" + a.source.substr(0, 4) + "_" +
                               std::to_string(k) + (wall[k] ? "_wall" : "") + ".png";
      cv::Mat both;
      cv::hconcat(culled.color, full.color, both);
      cv::imwrite(name, both);  // for a look at what failed (culled | whole mesh)
    }
  }
  return c;
}

// A ray caster over the airway's triangles as RenderAirway's cells hold
// them (wound outward): a uniform grid of triangle lists, walked cell by
// cell along the ray (Amanatides and Woo).
class RayCaster {
 public:
  RayCaster(const AirwayCells& cells, const TriangleMesh& mesh, float binMm = 1.5f)
      : cells_(cells), mesh_(mesh), bin_(binMm) {
    const std::size_t m = cells.indices.size() / 3;
    chunkOf_.resize(m);
    for (int k = 0; k < int(cells.chunks.size()); ++k)
      for (std::uint32_t i = cells.chunks[k].firstIndex / 3;
           i < (cells.chunks[k].firstIndex + cells.chunks[k].indexCount) / 3; ++i)
        chunkOf_[i] = k;
    Eigen::AlignedBox3f box;
    for (const Eigen::Vector3f& v : mesh.vertices) box.extend(v);
    origin_ = box.min().array() - bin_;
    dims_ = ((box.max() - origin_) / bin_).array().ceil().cast<int>() + 1;
    first_.assign(std::size_t(dims_.prod()) + 1, 0);
    auto binsOf = [&](std::size_t t, auto&& f) {
      Eigen::AlignedBox3f b;
      for (int j = 0; j < 3; ++j) b.extend(vertex(t, j));
      const Eigen::Vector3i lo = ((b.min() - origin_) / bin_).array().floor().cast<int>(),
                            hi = ((b.max() - origin_) / bin_).array().floor().cast<int>();
      for (int z = lo.z(); z <= hi.z(); ++z)
        for (int y = lo.y(); y <= hi.y(); ++y)
          for (int x = lo.x(); x <= hi.x(); ++x) f(index({x, y, z}));
    };
    for (std::size_t t = 0; t < m; ++t) binsOf(t, [&](std::size_t i) { ++first_[i + 1]; });
    for (std::size_t i = 0; i + 1 < first_.size(); ++i) first_[i + 1] += first_[i];
    items_.resize(first_.back());
    std::vector<std::uint32_t> fill(first_.begin(), first_.end() - 1);
    for (std::size_t t = 0; t < m; ++t)
      binsOf(t, [&](std::size_t i) { items_[fill[i]++] = std::uint32_t(t); });
  }

  // The chunk of the first triangle along o + t d (d unit), tMin <= t <= tMax,
  // that the renderer draws: seen from inside (its inner face), or either face
  // if `twoSided`; -1 if none.
  int firstChunk(const Eigen::Vector3f& o, const Eigen::Vector3f& d, float tMin, float tMax,
                 bool twoSided) const {
    Eigen::Vector3f p = (o - origin_) / bin_;
    Eigen::Vector3i c = p.array().floor().cast<int>();
    Eigen::Vector3i step;
    Eigen::Vector3f next, delta;  // t of the next bin boundary per axis, t per bin
    for (int a = 0; a < 3; ++a) {
      step[a] = d[a] > 0 ? 1 : -1;
      delta[a] = d[a] != 0 ? bin_ / std::abs(d[a]) : std::numeric_limits<float>::infinity();
      const float edge = d[a] > 0 ? float(c[a] + 1) - p[a] : p[a] - float(c[a]);
      next[a] = d[a] != 0 ? edge * delta[a] : std::numeric_limits<float>::infinity();
    }
    float best = tMax;
    int chunk = -1;
    float tIn = 0;
    while (tIn <= best && (c.array() >= 0).all() && (c.array() < dims_.array()).all()) {
      const std::size_t i = index(c);
      for (std::uint32_t k = first_[i]; k < first_[i + 1]; ++k) {
        const std::size_t t = items_[k];
        const Eigen::Vector3f a = vertex(t, 0), e1 = vertex(t, 1) - a, e2 = vertex(t, 2) - a;
        const Eigen::Vector3f n = e1.cross(e2);
        if (!twoSided && n.dot(d) <= 0) continue;  // its outer face: culled
        const Eigen::Vector3f q = d.cross(e2);
        const float det = e1.dot(q);
        if (std::abs(det) < 1e-12f) continue;
        const Eigen::Vector3f s = o - a;
        const float u = s.dot(q) / det;
        if (u < 0 || u > 1) continue;
        const Eigen::Vector3f r = s.cross(e1);
        const float v = d.dot(r) / det;
        if (v < 0 || u + v > 1) continue;
        const float h = e2.dot(r) / det;
        if (h >= tMin && h < best) best = h, chunk = chunkOf_[t];
      }
      int a = 0;
      if (next[1] < next[a]) a = 1;
      if (next[2] < next[a]) a = 2;
      tIn = next[a];
      next[a] += delta[a];
      c[a] += step[a];
    }
    return chunk;
  }

 private:
  std::size_t index(const Eigen::Vector3i& c) const {
    return std::size_t(c.x()) + std::size_t(dims_.x()) * (c.y() + std::size_t(dims_.y()) * c.z());
  }
  Eigen::Vector3f vertex(std::size_t t, int j) const {
    return mesh_.vertices[cells_.indices[3 * t + j]];
  }
  const AirwayCells& cells_;
  const TriangleMesh& mesh_;
  float bin_;
  Eigen::Vector3f origin_;
  Eigen::Vector3i dims_;
  std::vector<std::uint32_t> first_, items_;
  std::vector<int> chunkOf_;
};

struct Culling {
  int poses = 0, posesMissing = 0, rays = 0, raysHit = 0, raysMissing = 0, worstPose = -1;
};

// Portal culling against brute force, without pixels: a grid of rays
// through the view of each pose (as the renderer places it: in the lumen);
// the chunk each one meets first must be among visibleChunks'.
Culling checkCulling(const Airway& a, const RenderAirway& ra, const std::vector<Camera>& cams,
                     int raysPerSide) {
  const AirwayCells& cells = ra.cells();
  const RayCaster caster(cells, a.surface);
  Culling out;
  std::vector<int> visible;
  std::vector<char> drawn(cells.chunks.size());
  int worst = 0;
  for (std::size_t k = 0; k < cams.size(); ++k) {
    const LumenCamera lc = cameraInLumen(cams[k], a.sdf, kSize, kSize);
    const Camera& cam = lc.camera;
    visible.clear();
    if (lc.clear) {
      visibleChunks(cells, cam, kSize, kSize, visible);
    } else {  // no lumen behind the tip: the renderer culls by the frustum only
      frustumChunks(cells, cam, kSize, kSize, visible);
    }
    std::fill(drawn.begin(), drawn.end(), 0);
    for (int c : visible) drawn[c] = 1;
    const Eigen::Vector2d th = tanHalfExtents(cam, kSize, kSize);
    const Eigen::Matrix3d rot = cam.worldFromCamera.linear();
    int missing = 0;
    for (int i = 0; i < raysPerSide; ++i)
      for (int j = 0; j < raysPerSide; ++j) {
        const double u = (2 * (j + 0.5) / raysPerSide - 1) * th.x(),
                     v = (2 * (i + 0.5) / raysPerSide - 1) * th.y();
        const Eigen::Vector3d dc = Eigen::Vector3d(v, u, 1).normalized();  // +x up, +y right
        const float cosz = float(dc.z());
        const int chunk =
            caster.firstChunk(cam.position().cast<float>(), (rot * dc).cast<float>(),
                              float(cam.nearMm) / cosz, float(cam.farMm) / cosz, !lc.clear);
        ++out.rays;
        out.raysHit += chunk >= 0;
        if (chunk >= 0 && !drawn[chunk]) ++missing;
      }
    ++out.poses;
    out.raysMissing += missing;
    out.posesMissing += missing > 0;
    if (missing > worst) worst = missing, out.worstPose = int(k);
  }
  return out;
}

void expectComplete(const Coverage& c) {
  EXPECT_EQ(c.posesWithBackground, 0)
      << "of " << c.poses << " poses; worst " << c.worstBackground << " background pixels";
  EXPECT_LE(c.worstCullingDiff, 0.001);
  EXPECT_GT(c.pulledBack, 0)
      << "no pose needed the camera pulled back: the wall poses test nothing";
  std::cout << c.poses << " poses, " << c.pulledBack << " pulled back, worst culling difference "
            << 100 * c.worstCullingDiff << "% of the pixels\n";
}

TEST(RenderCoverage, RealTreeShowsNoBackground) {
  const RenderAirway ra(test::realTree());
  expectComplete(checkCoverage(test::realTree(), ra, 300, 8, 1));
}

// The real tree at its own 0.5 mm (1M triangles): drawn with the coarse
// level (render/airway_lod.h) for wide and far walls, seams and all; culled
// and whole the same. Seed 4's pose 28 was 89% background culled (the walk's
// start; RenderCulling tests the culling of many more poses, without pixels).
TEST(RenderCoverage, RealTreeAtFullSizeWithItsCoarseLevelShowsNoBackground) {
  const Airway& a = test::fullSizeRealTree();
  ASSERT_GT(a.surface.triangles.size(), 300000u) << "large enough for the coarse level";
  const RenderAirway ra(a);
  expectComplete(checkCoverage(a, ra, 60, 8, 4));  // pose 28: see RenderCulling below
}

// The culling of `count` random poses (seed `seed`) against rays, 16 x 16 a pose.
void expectCullingComplete(const Airway& a, const RenderAirway& ra, int count, int maxGeneration,
                           unsigned seed) {
  std::vector<bool> wall;
  const Culling c = checkCulling(a, ra, randomPoses(a, count, maxGeneration, seed, &wall), 16);
  EXPECT_EQ(c.posesMissing, 0) << "of " << c.poses << " poses (seed " << seed << "); worst: pose "
                               << c.worstPose << ", " << c.raysMissing << " of " << c.rays
                               << " rays in all meet a chunk not drawn";
  EXPECT_GT(c.raysHit, 0.9 * c.rays) << "the rays should meet the walls";
}

TEST(RenderCulling, RealTreeDrawsEveryChunkARayMeets) {
  const Airway& a = test::realTree();
  const RenderAirway ra(a);
  expectCullingComplete(a, ra, 1000, 8, 6);
}

// The production tree. Seed 4's pose 28 (nearest centerline: a generation-8
// bronchus that runs into a generation-3 one's wall; the camera in the
// latter's lumen) missed 75 of 81 rays when the walk started at the nearest
// centerline and no contact joined the two; 3 more of these 1000 poses missed some.
TEST(RenderCulling, RealTreeAtFullSizeDrawsEveryChunkARayMeets) {
  const Airway& a = test::fullSizeRealTree();
  const RenderAirway ra(a);
  expectCullingComplete(a, ra, 1000, 8, 4);
}

TEST(RenderCoverage, RealSizedMeshAirwayShowsNoBackground) {
  AirwayOptions o;
  o.sdfSpacing = 0.7;
  const TriangleMesh mesh =
      airwayFromCenterline(pruneGenerations(readBranchTable(builtinTreePath()), 6), "tree6", o)
          .surface;
  const Airway a = airwayFromMesh(mesh, "mesh of the real tree to generation 6", {});
  const RenderAirway ra(a);
  expectComplete(checkCoverage(a, ra, 200, 6, 2));
  expectCullingComplete(a, ra, 1000, 6, 7);
}

TEST(RenderCoverage, CtAirwayShowsNoBackground) {
  SyntheticCtOptions o;
  o.spacing = 1.0;
  o.maxGeneration = 5;
  const SyntheticCt sct = makeSyntheticCt(readBranchTable(builtinTreePath()), o);
  const CtAirway ct = airwayFromCt(sct.ct);
  const RenderAirway ra(ct.airway);
  expectComplete(checkCoverage(ct.airway, ra, 200, 5, 3));
  expectCullingComplete(ct.airway, ra, 1000, 5, 8);
}

TEST(RenderCoverage, CameraPressedIntoTheWallIsPulledBackIntoTheLumen) {
  const Airway& a = test::realTree();
  const Branch& trachea = a.centerline.branches[0];
  const Eigen::Vector3d mid = 0.5 * (trachea.points.front() + trachea.points.back());
  const Eigen::Vector3d axis = trachea.direction(), side = axis.unitOrthogonal();
  // 1 mm beyond the wall, looking 45 degrees into it.
  const double r = trachea.radii[trachea.radii.size() / 2];
  const Camera cam = cameraAt(mid + (r + 1) * side, std::sqrt(0.5) * (axis + side), 0.3);
  ASSERT_GT(a.sdf.value(cam.position()), 0) << "the pose should be outside the lumen";
  const LumenCamera lc = cameraInLumen(cam, a.sdf, kSize, kSize);
  ASSERT_TRUE(lc.clear);
  EXPECT_GT(lc.pulledBackMm, 1.0);
  EXPECT_LT(lc.pulledBackMm, 6.0);  // about (1 mm + room) / cos 45 deg, plus the SDF's error
  EXPECT_LE(a.sdf.value(lc.camera.position()), -kLumenRoomMm + 1e-6);
  EXPECT_LE(nearPlaneReach(lc.camera, kSize, kSize) + 0.1,
            -a.sdf.value(lc.camera.position()) + 1e-6);
  EXPECT_TRUE((lc.camera.forward() - cam.forward()).norm() < 1e-12) << "same view axis";
  const RenderAirway ra(a);
  Renderer rr(kSize, kSize);
  Scene s;
  s.airway = &ra;
  const RenderedImage f = rr.render(s, cam, greenBackground(), true);
  EXPECT_EQ(backgroundPixels(f.color), 0);
  EXPECT_NEAR(f.pulledBackMm, lc.pulledBackMm, 1e-12);
  // The wall it was pressed into fills the centre of the view, close.
  EXPECT_LT(f.depth.at<float>(kSize / 2, kSize / 2), 2 * lc.pulledBackMm + 2);
}

}  // namespace
}  // namespace endoguide
