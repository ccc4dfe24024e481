// The wall's vertex normals for the highlight (render/airway_normals.h): the
// SDF's central differences against the exact normal of a capsule airway,
// where the extracted surface's own normals scatter (the flat highlight
// facets in the real tree's ~1 mm bronchi, issue 13).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "model/anatomy/airway.h"
#include "model/anatomy/phantoms.h"
#include "model/base/parallel_tasks.h"
#include "render/airway_cells.h"
#include "render/airway_normals.h"
#include "tests/unit/render_fixtures.h"

namespace endoguide {
namespace {

double degrees(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180 / M_PI;
}

// A straight tube of `radius` mm, 40 mm long, oblique to the voxel grid (along an axis-aligned
// one the extracted surface is symmetric and its normals exact).
Airway obliqueTube(double radius, const Eigen::Vector3d& dir) {
  CenterlineGraph g;
  Branch b;
  b.points = {Eigen::Vector3d::Zero(), 40 * dir.normalized()};
  b.radii = {radius, radius};
  g.branches.push_back(b);
  g.linkChildren();
  AirwayOptions o;
  o.sdfSpacing = 0.5;
  return airwayFromCenterline(g, "oblique tube", o);
}

// Mean angle (deg) to the radial direction off the segment s-e, over the vertices more than
// 3 radii from its ends.
double meanError(const TriangleMesh& m, const std::vector<Eigen::Vector3f>& normals,
                 const Eigen::Vector3d& s, const Eigen::Vector3d& e, double radius, int* count) {
  double sum = 0;
  *count = 0;
  const double len = (e - s).norm();
  for (std::size_t i = 0; i < m.vertices.size(); ++i) {
    const Eigen::Vector3d p = m.vertices[i].cast<double>();
    const double t = (p - s).dot(e - s) / (len * len);
    if (t * len < 3 * radius || (1 - t) * len < 3 * radius) continue;
    sum += degrees(normals[i].cast<double>(), p - (s + t * (e - s)));
    ++*count;
  }
  return *count ? sum / *count : 0;
}

TEST(RenderNormals, ThinObliqueTubeAtHalfAMillimetreVoxels) {
  for (const double radius : {1.0, 3.0})
    for (const Eigen::Vector3d& dir : {Eigen::Vector3d(1, 2, -3), Eigen::Vector3d(-2, 0.5, -1)}) {
      const Airway a = obliqueTube(radius, dir);
      ASSERT_EQ(a.surface.normals.size(), a.surface.vertices.size());
      const std::vector<Eigen::Vector3f> n = sdfVertexNormals(a.surface, a.sdf, a.surface.normals);
      const Eigen::Vector3d s = Eigen::Vector3d::Zero(), e = 40 * dir.normalized();
      int count = 0;
      const double mesh = meanError(a.surface, a.surface.normals, s, e, radius, &count);
      const double sdf = meanError(a.surface, n, s, e, radius, &count);
      ASSERT_GT(count, 100);
      std::printf("radius %.0f mm: mean error of the mesh's normals %.2f deg, the SDF's %.2f deg\n",
                  radius, mesh, sdf);
      EXPECT_LT(sdf, radius < 2 ? 2.0 : 0.5) << radius;
      if (radius < 2) EXPECT_GT(mesh, 3 * sdf);  // what made the highlight's facets
      for (const Eigen::Vector3f& v : n) EXPECT_NEAR(v.norm(), 1.0f, 1e-5f);
    }
}

// The full-size real tree's small bronchi (generation >= 4, radius <= 1.5 mm, one straight
// segment each), away from their ends: the capsule's normal is radial off the segment.
TEST(RenderNormals, RealTreeSmallBronchiFollowTheirCapsules) {
  const Airway& a = test::fullSizeRealTree();
  const TriangleMesh& m = a.surface;
  const AirwayCells cells = partitionAirway(m, a.centerline);
  std::vector<int> cellOf(m.vertices.size(), -1);
  for (const AirwayChunk& c : cells.chunks)
    for (std::uint32_t i = c.firstIndex; i < c.firstIndex + c.indexCount; ++i)
      cellOf[cells.indices[i]] = c.cell;
  const std::vector<Eigen::Vector3f> n = sdfVertexNormals(m, a.sdf, m.normals);
  double meshSum = 0, sdfSum = 0;
  int count = 0;
  for (std::size_t v = 0; v < m.vertices.size(); ++v) {
    if (cellOf[v] < 0) continue;
    const Branch& b = a.centerline.branches[cellOf[v]];
    if (b.generation < 4 || b.points.size() != 2 || b.radii.front() > 1.5) continue;
    const Eigen::Vector3d p = m.vertices[v].cast<double>(), s = b.points.front(),
                          e = b.points.back();
    const double len = (e - s).norm(), t = (p - s).dot(e - s) / (len * len);
    if (t * len < 3 * b.radii.front() || (1 - t) * len < 3 * b.radii.front()) continue;
    const Eigen::Vector3d radial = p - (s + t * (e - s));
    meshSum += degrees(m.normals[v].cast<double>(), radial);
    sdfSum += degrees(n[v].cast<double>(), radial);
    ++count;
  }
  ASSERT_GT(count, 10000);
  std::printf("%d vertices: mean error of the mesh's normals %.2f deg, the SDF's %.2f deg\n", count,
              meshSum / count, sdfSum / count);
  EXPECT_LT(sdfSum / count, 5.0);
  EXPECT_GT(meshSum / count, 10.0);  // the old normals fail the bound above
}

// The coarse level's vertices (a surface of every second voxel, render/airway_lod.h) take the
// fine SDF's differences over a coarse voxel either side. Along a straight tube both reaches
// follow the wall; where a branch bends (two capsules of its centerline meet at a crease: the
// real tree's wide branches bend at every centerline point), half a fine voxel turns the
// normal across the crease within a voxel or two, and the sharp highlight's edge kinked there
// (the zigzag on the wide branches' coarse walls near the camera). Over a coarse voxel the turn
// spreads over a few millimetres.
TEST(RenderNormals, CoarseWallTurnsGentlyAtABend) {
  for (const double radius : {4.0, 7.0}) {
    CenterlineGraph g;
    Branch b;
    const Eigen::Vector3d d0 = Eigen::Vector3d(1, 2, -3).normalized(),
                          d1 = (d0 + 0.4 * d0.unitOrthogonal()).normalized();  // ~22 deg
    b.points = {Eigen::Vector3d::Zero(), 50 * d0, 50 * d0 + 50 * d1};
    b.radii = {radius, radius, radius};
    g.branches.push_back(b);
    g.linkChildren();
    AirwayOptions o;
    o.sdfSpacing = 0.5;
    const Airway fine = airwayFromCenterline(g, "bent tube", o);
    o.sdfSpacing = 1.0;
    const Airway coarse = airwayFromCenterline(g, "bent tube, coarse", o);
    const TriangleMesh& m = coarse.surface;
    const std::vector<Eigen::Vector3f> half = sdfVertexNormals(m, fine.sdf, m.normals),
                                       wide = sdfVertexNormals(m, fine.sdf, m.normals, 2.0);
    // The first segment, away from the bend and the end: both follow the wall.
    int count = 0;
    EXPECT_LT(meanError(m, wide, Eigen::Vector3d::Zero(), 50 * d0, radius, &count), 0.5);
    ASSERT_GT(count, 50);
    EXPECT_LT(meanError(m, half, Eigen::Vector3d::Zero(), 50 * d0, radius, &count), 0.5);
    // At the bend: the steepest turn of the normal along the branch (over the mesh's edges
    // within 25 deg of the axis there and within 2 radii of the joint; 0 on a straight tube).
    const Eigen::Vector3d joint = 50 * d0, axis = (d0 + d1).normalized();
    auto steepest = [&](const std::vector<Eigen::Vector3f>& n) {
      double most = 0;
      for (const Eigen::Vector3i& t : m.triangles)
        for (int a = 0; a < 3; ++a) {
          const Eigen::Vector3d p = m.vertices[t[a]].cast<double>(),
                                q = m.vertices[t[(a + 1) % 3]].cast<double>();
          if ((p - joint).norm() > 2 * radius || std::abs((q - p).normalized().dot(axis)) < 0.9)
            continue;
          most = std::max(most, degrees(n[t[a]].cast<double>(), n[t[(a + 1) % 3]].cast<double>()) /
                                    (p - q).norm());
        }
      return most;
    };
    const double halfRate = steepest(half), wideRate = steepest(wide);
    std::printf(
        "radius %.0f mm, coarse wall at a 22 deg bend: steepest turn along it %.1f deg/mm at half "
        "a fine voxel, %.1f at a coarse voxel\n",
        radius, halfRate, wideRate);
    EXPECT_LT(wideRate, 0.8 * halfRate);
    for (const Eigen::Vector3f& v : wide) EXPECT_NEAR(v.norm(), 1.0f, 1e-5f);
  }
}

TEST(RenderNormals, TheSameForAnyThreadCount) {
  const Airway a = obliqueTube(1.5, Eigen::Vector3d(1, -1, -2));
  setDefaultThreads(1);
  const std::vector<Eigen::Vector3f> one = sdfVertexNormals(a.surface, a.sdf, a.surface.normals);
  setDefaultThreads(3);
  const std::vector<Eigen::Vector3f> three = sdfVertexNormals(a.surface, a.sdf, a.surface.normals);
  setDefaultThreads(0);
  EXPECT_EQ(one, three);
}

TEST(RenderNormals, WithoutAnSdfOrOutsideItTheMeshsOwn) {
  TubeParameters p;
  p.length = 20, p.radius = 2;
  AirwayOptions o;
  o.sdfSpacing = 0.5;
  const Airway a = straightTube(p, o);
  EXPECT_EQ(sdfVertexNormals(a.surface, SdfGrid(), a.surface.normals), a.surface.normals);
  TriangleMesh far = a.surface;  // moved out of the grid
  for (Eigen::Vector3f& v : far.vertices) v.x() += 1000;
  EXPECT_EQ(sdfVertexNormals(far, a.sdf, far.normals), far.normals);
  // Normals pointing into the lumen (more than 60 deg off the SDF's): kept.
  std::vector<Eigen::Vector3f> inward = a.surface.normals;
  for (Eigen::Vector3f& v : inward) v = -v;
  EXPECT_EQ(sdfVertexNormals(a.surface, a.sdf, inward), inward);
}

}  // namespace
}  // namespace endoguide
