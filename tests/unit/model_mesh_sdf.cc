// SDF of triangle meshes: distances equal brute force, signs match the
// analytic solid, open ends are capped, winding is not trusted.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <map>
#include <random>

#include "model/geometry/mesh_repair.h"
#include "model/geometry/mesh_sdf.h"

namespace endoguide {
namespace {

// A sphere of radius r: an icosahedron subdivided `levels` times, projected.
TriangleMesh sphereMesh(double r, int levels) {
  const double g = (1 + std::sqrt(5.0)) / 2;
  TriangleMesh m;
  for (auto v : {Eigen::Vector3f(-1, g, 0),
                 {1, g, 0},
                 {-1, -g, 0},
                 {1, -g, 0},
                 {0, -1, g},
                 {0, 1, g},
                 {0, -1, -g},
                 {0, 1, -g},
                 {g, 0, -1},
                 {g, 0, 1},
                 {-g, 0, -1},
                 {-g, 0, 1}})
    m.vertices.push_back(v.normalized() * float(r));
  m.triangles = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                 {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                 {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                 {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (int l = 0; l < levels; ++l) {
    std::vector<Eigen::Vector3i> next;
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      m.vertices.push_back((m.vertices[a] + m.vertices[b]).normalized() * float(r));
      return mid[key] = int(m.vertices.size()) - 1;
    };
    for (const auto& t : m.triangles) {
      const int a = midpoint(t[0], t[1]), b = midpoint(t[1], t[2]), c = midpoint(t[2], t[0]);
      next.insert(next.end(), {{t[0], a, c}, {t[1], b, a}, {t[2], c, b}, {a, b, c}});
    }
    m.triangles = next;
  }
  return m;
}

// An open tube of radius r along z from 0 to length: `sides` around, `rings` along.
TriangleMesh tubeMesh(double r, double length, int sides, int rings) {
  TriangleMesh m;
  for (int k = 0; k <= rings; ++k)
    for (int s = 0; s < sides; ++s) {
      const double a = 2 * M_PI * s / sides;
      m.vertices.emplace_back(float(r * std::cos(a)), float(r * std::sin(a)),
                              float(length * k / rings));
    }
  for (int k = 0; k < rings; ++k)
    for (int s = 0; s < sides; ++s) {
      const int a = k * sides + s, b = k * sides + (s + 1) % sides, c = a + sides, d = b + sides;
      m.triangles.emplace_back(a, b, d);
      m.triangles.emplace_back(a, d, c);
    }
  return m;
}

double bruteForceDistance(const TriangleMesh& m, const Eigen::Vector3d& p) {
  double best = 1e30;
  for (const auto& t : m.triangles) {
    // Closest point by dense barycentric refinement would be slow; use the exact
    // projection onto the plane or onto the edges.
    const Eigen::Vector3d a = m.vertices[t[0]].cast<double>(), b = m.vertices[t[1]].cast<double>(),
                          c = m.vertices[t[2]].cast<double>();
    const Eigen::Vector3d n = (b - a).cross(c - a).normalized();
    const Eigen::Vector3d q = p - n * n.dot(p - a);
    const bool in = (b - a).cross(q - a).dot(n) >= 0 && (c - b).cross(q - b).dot(n) >= 0 &&
                    (a - c).cross(q - c).dot(n) >= 0;
    double d = in ? (p - q).norm() : 1e30;
    for (auto [u, v] : {std::pair{a, b}, {b, c}, {c, a}}) {
      const double s = std::clamp((p - u).dot(v - u) / (v - u).squaredNorm(), 0.0, 1.0);
      d = std::min(d, (p - (u + s * (v - u))).norm());
    }
    best = std::min(best, d);
  }
  return best;
}

SdfGrid sdfOf(const TriangleMesh& closed, double spacing, float band, int threads = 0) {
  const Eigen::AlignedBox3f box = closed.bounds();
  SdfGrid grid = makeGrid(box.min().cast<double>(), box.max().cast<double>(), spacing, band);
  rasterizeMesh(closed, grid, threads);
  return grid;
}

TEST(MeshSdf, SphereDistanceMatchesBruteForceAndSignMatchesSolid) {
  const double r = 10, h = 0.5;
  const ClosedMesh closed = closeLumenMesh(sphereMesh(r, 4));
  EXPECT_TRUE(closed.loops.empty());
  EXPECT_NEAR(closed.volume, 4.0 / 3 * M_PI * r * r * r, 0.01 * closed.volume);
  const SdfGrid sdf = sdfOf(closed.mesh, h, 4.0f);
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> pick(0, int(sdf.voxels()) - 1);
  int checked = 0;
  double worst = 0;
  while (checked < 400) {
    const std::int64_t n = pick(rng);
    const int i = int(n % sdf.dims.x()), j = int(n / sdf.dims.x() % sdf.dims.y()),
              k = int(n / (std::int64_t(sdf.dims.x()) * sdf.dims.y()));
    const Eigen::Vector3d p = sdf.voxelCenter(i, j, k);
    const double analytic = p.norm() - r;
    if (std::abs(analytic) > 3.5) continue;  // inside the band, where distances are exact
    const double exact = bruteForceDistance(closed.mesh, p);
    worst = std::max(worst, std::abs(std::abs(sdf.at(i, j, k)) - exact));
    if (std::abs(analytic) > 0.1) EXPECT_EQ(sdf.at(i, j, k) < 0, analytic < 0) << p.transpose();
    ++checked;
  }
  EXPECT_LT(worst, 0.1 * h);
  EXPECT_FLOAT_EQ(sdf.value(Eigen::Vector3d::Zero()), -4.0f);  // deep inside: clamped to -band
  EXPECT_FLOAT_EQ(sdf.value(Eigen::Vector3d(0, 0, r + 5)), 4.0f);
}

TEST(MeshSdf, ThreadCountDoesNotChangeTheResult) {
  const ClosedMesh closed = closeLumenMesh(sphereMesh(6, 3));
  const SdfGrid one = sdfOf(closed.mesh, 0.4, 3.0f, 1);
  const SdfGrid two = sdfOf(closed.mesh, 0.4, 3.0f, 2);
  const SdfGrid five = sdfOf(closed.mesh, 0.4, 3.0f, 5);
  const SdfGrid eight = sdfOf(closed.mesh, 0.4, 3.0f, 8);
  ASSERT_GE(one.dims.z(), 5 * 8);  // 5+ brick layers of 8 voxels: tasks to share
  EXPECT_TRUE(sameValues(one, two));
  EXPECT_TRUE(sameValues(one, five));
  EXPECT_TRUE(sameValues(one, eight));
}

TEST(MeshSdf, WindingIsNotTrusted) {
  TriangleMesh m = sphereMesh(6, 3);
  const SdfGrid reference = sdfOf(closeLumenMesh(m).mesh, 0.5, 3.0f);
  // Inverted, and every third triangle flipped once more.
  for (std::size_t t = 0; t < m.triangles.size(); ++t) {
    std::swap(m.triangles[t][1], m.triangles[t][2]);
    if (t % 3 == 0) std::swap(m.triangles[t][0], m.triangles[t][1]);
  }
  const SdfGrid sdf = sdfOf(closeLumenMesh(m).mesh, 0.5, 3.0f);
  ASSERT_EQ(sdf.voxels(), reference.voxels());
  const std::vector<float> got = denseValues(sdf), want = denseValues(reference);
  for (std::size_t v = 0; v < got.size(); ++v) {
    ASSERT_NEAR(got[v], want[v], 0.1 * 0.5) << v;  // propagation order differs
    ASSERT_EQ(got[v] < 0, want[v] < 0) << v;
  }
}

TEST(MeshSdf, OpenTubeIsCappedAtBothEnds) {
  const double r = 5, length = 40;
  const ClosedMesh closed = closeLumenMesh(tubeMesh(r, length, 48, 40));
  ASSERT_EQ(closed.loops.size(), 2u);
  for (const BoundaryLoop& loop : closed.loops) {
    EXPECT_NEAR(loop.meanRadius, r, 1e-4);
    EXPECT_NEAR(loop.area, 48 / 2.0 * r * r * std::sin(2 * M_PI / 48), 1e-3);
    // The cap normal points out of the lumen: away from the tube's middle.
    EXPECT_GT(loop.normal.dot(loop.centroid - Eigen::Vector3d(0, 0, length / 2)),
              0.99 * length / 2);
  }
  EXPECT_NEAR(closed.volume, 48 / 2.0 * r * r * std::sin(2 * M_PI / 48) * length,
              1e-2 * closed.volume);
  const SdfGrid sdf = sdfOf(closed.mesh, 0.5, 4.0f);
  for (double z : {0.5, 5.0, 20.0, 39.5}) EXPECT_LT(sdf.value({0, 0, z}), 0) << z;
  for (double z : {-0.5, -3.0, 40.5, 43.0}) EXPECT_GT(sdf.value({0, 0, z}), 0) << z;
  EXPECT_NEAR(sdf.value({0, 0, 20}), -4.0, 1e-6);  // beyond the band: clamped
  EXPECT_NEAR(sdf.value({3, 0, 20}), -1.97, 0.1);  // r cos(pi/48) - 3 to the facet
  EXPECT_NEAR(sdf.value({7, 0, 20}), 2.0, 0.1);
  EXPECT_NEAR(sdf.value({0, 0, 38}), -2.0, 0.1);  // 2 mm below the cap
}

}  // namespace
}  // namespace endoguide
