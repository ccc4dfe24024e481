// SdfGrid's bricked storage (issue 17): every read gives the bits a dense
// array written the same way would hold (at, value, gradient, readBox),
// through tiles, prune, copies and threads; the slab-wise surface
// extraction gives the triangles of one pass over the whole grid.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <map>
#include <memory>
#include <random>
#include <thread>

#include "model/base/parallel_tasks.h"
#include "model/geometry/capsule_sdf.h"
#include "model/geometry/capsule_union_sdf.h"
#include "model/geometry/sdf_grid.h"
#include "model/geometry/surface_from_sdf.h"

namespace endoguide {
namespace {

// The dense reference: the storage SdfGrid had before bricks.
struct Dense {
  Eigen::Vector3i dims;
  std::vector<float> v;
  float at(int i, int j, int k) const {
    return v[std::size_t(i + std::int64_t(dims.x()) * (j + std::int64_t(dims.y()) * k))];
  }
};

// The trilinear value as the dense grid computed it (the same operations).
float denseValue(const Dense& d, const SdfGrid& g, const Eigen::Vector3d& p) {
  const double inv = 1.0 / g.spacing;
  const double gx = (p.x() - g.origin.x()) * inv, gy = (p.y() - g.origin.y()) * inv,
               gz = (p.z() - g.origin.z()) * inv;
  const int i = int(std::floor(gx)), j = int(std::floor(gy)), k = int(std::floor(gz));
  if (i < 0 || j < 0 || k < 0 || i + 1 >= d.dims.x() || j + 1 >= d.dims.y() || k + 1 >= d.dims.z())
    return g.band;
  const float fx = float(gx - i), fy = float(gy - j), fz = float(gz - k);
  const float c00 = d.at(i, j, k) + fx * (d.at(i + 1, j, k) - d.at(i, j, k));
  const float c10 = d.at(i, j + 1, k) + fx * (d.at(i + 1, j + 1, k) - d.at(i, j + 1, k));
  const float c01 = d.at(i, j, k + 1) + fx * (d.at(i + 1, j, k + 1) - d.at(i, j, k + 1));
  const float c11 =
      d.at(i, j + 1, k + 1) + fx * (d.at(i + 1, j + 1, k + 1) - d.at(i, j + 1, k + 1));
  const float c0 = c00 + fy * (c10 - c00), c1 = c01 + fy * (c11 - c01);
  return c0 + fz * (c1 - c0);
}

bool sameBits(float a, float b) {
  return std::memcmp(&a, &b, 4) == 0;
}

void expectSame(const Dense& d, const SdfGrid& g, std::mt19937& rng, const char* what) {
  ASSERT_EQ(g.dims, d.dims) << what;
  std::size_t bad = 0;
  for (int k = 0; k < d.dims.z(); ++k)
    for (int j = 0; j < d.dims.y(); ++j)
      for (int i = 0; i < d.dims.x(); ++i) bad += !sameBits(g.at(i, j, k), d.at(i, j, k));
  EXPECT_EQ(bad, 0u) << what;
  // Queries everywhere, also outside and on brick edges.
  std::uniform_real_distribution<double> u(-0.25, 1.25);  // of the grid's extent
  for (int q = 0; q < 3000; ++q) {
    const Eigen::Vector3d f(u(rng), u(rng), u(rng));
    Eigen::Vector3d p =
        g.origin + g.spacing * (f.array() * (d.dims.cast<double>().array() - 1)).matrix();
    if (q % 5 == 0)  // on the lattice of a brick's last voxel
      p = g.voxelCenter(8 * (q % 3) + 7, (q / 3) % std::max(1, d.dims.y()), q % 4);
    if (q % 7 == 0)  // on the far faces, where the last cell ends
      p[q % 3] = g.origin[q % 3] + g.spacing * (d.dims[q % 3] - 1);
    if (q % 11 == 0)  // just inside the far faces
      p[q % 3] = std::nextafter(g.origin[q % 3] + g.spacing * (d.dims[q % 3] - 1), -1e300);
    ASSERT_TRUE(sameBits(g.value(p), denseValue(d, g, p))) << what << " at " << p.transpose();
  }
  // Far away, NaN: +band (the dense grid's int(floor) of those is out of range too).
  for (const double far : {1e300, -1e300, double(NAN), 3e9, -3e9}) {
    for (int axis = 0; axis < 3; ++axis) {
      Eigen::Vector3d p = g.origin;
      p[axis] = far;
      EXPECT_TRUE(sameBits(g.value(p), g.band)) << what << " at " << p.transpose();
    }
  }
}

TEST(SdfBricks, EveryReadIsTheDenseGridsBitForBit) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 12; ++trial) {
    const Eigen::Vector3i dims(1 + int(rng() % 30), 1 + int(rng() % 30), 1 + int(rng() % 30));
    const float band = 1.5f + float(trial) / 4;
    SdfGrid g =
        makeGridAt(Eigen::Vector3d(-3.25, 1.5, 0.125 * trial), 0.4 + 0.1 * trial, dims, band);
    Dense d{dims, std::vector<float>(std::size_t(dims.prod()), band)};
    EXPECT_EQ(g.valueBricks(), 0u);
    expectSame(d, g, rng, "fresh");
    // Writes of every kind: +band (no brick needed), -band, distances, -0,
    // and whole boxes of -band (bricks that prune to tiles).
    for (int w = 0; w < 400; ++w) {
      const int i = int(rng() % unsigned(dims.x())), j = int(rng() % unsigned(dims.y())),
                k = int(rng() % unsigned(dims.z()));
      const unsigned r = rng() % 5;
      const float v = r == 0   ? band
                      : r == 1 ? -band
                      : r == 2 ? -0.0f
                               : float(int(rng() % 2001) - 1000) / 1000 * band;
      g.set(i, j, k, v);
      d.v[std::size_t(g.index(i, j, k))] = v;
    }
    for (int k = 0; k < std::min(dims.z(), 16); ++k)
      for (int j = 0; j < std::min(dims.y(), 16); ++j)
        for (int i = 0; i < std::min(dims.x(), 16); ++i) {
          g.set(i, j, k, -band);
          d.v[std::size_t(g.index(i, j, k))] = -band;
        }
    expectSame(d, g, rng, "written");
    const std::size_t before = g.valueBricks();
    g.prune();
    EXPECT_LE(g.valueBricks(), before);
    expectSame(d, g, rng, "pruned");
    // A copy holds the same bits and is independent; a move keeps them.
    SdfGrid copy = g;
    expectSame(d, copy, rng, "copied");
    copy.set(0, 0, 0, 0.25f);
    EXPECT_TRUE(sameBits(g.at(0, 0, 0), d.at(0, 0, 0)));
    EXPECT_EQ(sameValues(copy, g), sameBits(d.at(0, 0, 0), 0.25f));
    SdfGrid moved = std::move(copy);
    EXPECT_TRUE(sameBits(moved.at(0, 0, 0), 0.25f));
    SdfGrid assigned;
    assigned = g;
    EXPECT_TRUE(sameValues(assigned, g));
    // Gradients: the dense grid's formula on the dense values.
    for (int q = 0; q < 200; ++q) {
      const Eigen::Vector3d p =
          g.origin + g.spacing * Eigen::Vector3d(double(rng() % 1000) / 1000 * dims.x(),
                                                 double(rng() % 1000) / 1000 * dims.y(),
                                                 double(rng() % 1000) / 1000 * dims.z());
      const Eigen::Vector3d f = (p - g.origin) / g.spacing;
      const int i = int(std::floor(f.x())), j = int(std::floor(f.y())), k = int(std::floor(f.z()));
      if (i + 1 >= dims.x() || j + 1 >= dims.y() || k + 1 >= dims.z()) {
        EXPECT_EQ(g.gradient(p), Eigen::Vector3d::Zero());
        continue;
      }
      const double fx = f.x() - i, fy = f.y() - j, fz = f.z() - k;
      auto v = [&](int a, int b, int c) { return double(d.at(i + a, j + b, k + c)); };
      const double dx = (1 - fy) * (1 - fz) * (v(1, 0, 0) - v(0, 0, 0)) +
                        fy * (1 - fz) * (v(1, 1, 0) - v(0, 1, 0)) +
                        (1 - fy) * fz * (v(1, 0, 1) - v(0, 0, 1)) +
                        fy * fz * (v(1, 1, 1) - v(0, 1, 1));
      const double dy = (1 - fx) * (1 - fz) * (v(0, 1, 0) - v(0, 0, 0)) +
                        fx * (1 - fz) * (v(1, 1, 0) - v(1, 0, 0)) +
                        (1 - fx) * fz * (v(0, 1, 1) - v(0, 0, 1)) +
                        fx * fz * (v(1, 1, 1) - v(1, 0, 1));
      const double dz = (1 - fx) * (1 - fy) * (v(0, 0, 1) - v(0, 0, 0)) +
                        fx * (1 - fy) * (v(1, 0, 1) - v(1, 0, 0)) +
                        (1 - fx) * fy * (v(0, 1, 1) - v(0, 1, 0)) +
                        fx * fy * (v(1, 1, 1) - v(1, 1, 0));
      const Eigen::Vector3d want = Eigen::Vector3d(dx, dy, dz) / g.spacing;
      if (std::isnan(want.sum())) continue;  // no NaNs are written here; kept general
      EXPECT_EQ(g.gradient(p), want);
      EXPECT_EQ(assigned.gradient(p), want);
    }
    // readBox: any box, brick row by brick row.
    for (int q = 0; q < 20; ++q) {
      const Eigen::Vector3i lo(int(rng() % unsigned(dims.x())), int(rng() % unsigned(dims.y())),
                               int(rng() % unsigned(dims.z())));
      const Eigen::Vector3i size(1 + int(rng() % unsigned(dims.x() - lo.x())),
                                 1 + int(rng() % unsigned(dims.y() - lo.y())),
                                 1 + int(rng() % unsigned(dims.z() - lo.z())));
      std::vector<float> box(std::size_t(size.prod()));
      g.readBox(lo, size, box.data());
      std::size_t n = 0, bad = 0;
      for (int k = 0; k < size.z(); ++k)
        for (int j = 0; j < size.y(); ++j)
          for (int i = 0; i < size.x(); ++i)
            bad += !sameBits(box[n++], d.at(lo.x() + i, lo.y() + j, lo.z() + k));
      EXPECT_EQ(bad, 0u);
    }
    const std::vector<float> all = denseValues(g);
    EXPECT_EQ(std::memcmp(all.data(), d.v.data(), all.size() * 4), 0);
  }
}

TEST(SdfBricks, TilesCostNoMemoryAndPruneFindsThem) {
  SdfGrid g = makeGridAt(Eigen::Vector3d::Zero(), 1.0, Eigen::Vector3i(64, 64, 64), 2.0f);
  EXPECT_EQ(g.valueBricks(), 0u);
  EXPECT_LT(g.memoryBytes(), 64u * 64 * 64 * 4 / 100);
  g.set(3, 3, 3, 2.0f);  // +band on a +band tile: nothing to store
  EXPECT_EQ(g.valueBricks(), 0u);
  for (int k = 8; k < 16; ++k)
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i < 8; ++i) g.set(i, j, k, -2.0f);
  g.set(20, 20, 20, 0.5f);
  EXPECT_EQ(g.valueBricks(), 2u);
  g.prune();
  EXPECT_EQ(g.valueBricks(), 1u);
  EXPECT_EQ(g.brickKind(g.brickNumber(0, 0, 1)), SdfGrid::Brick::kMinus);
  EXPECT_EQ(g.at(4, 4, 12), -2.0f);
  g.set(20, 20, 20, 2.0f);
  g.prune();
  EXPECT_EQ(g.valueBricks(), 0u);
  // -0.0 is not +0.0, NaN is kept: prune compares bits.
  g.set(1, 1, 1, std::numeric_limits<float>::quiet_NaN());
  g.prune();
  EXPECT_TRUE(std::isnan(g.at(1, 1, 1)));
  EXPECT_EQ(g.valueBricks(), 1u);
}

// Four threads set the n^3 grid's voxels at once, each its own rows j (so
// they share bricks), to (i + n j + n^2 k) / n^3; returns the voxels that do not
// hold their value afterwards (a lost write).
std::size_t writeRowsInFourThreads(SdfGrid& g, int n) {
  const auto value = [n](int i, int j, int k) {
    return float(i + n * (j + n * k)) / float(n * n * n);
  };
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([&g, &value, n, t] {
      for (int k = 0; k < n; ++k)
        for (int j = t; j < n; j += 4)
          for (int i = 0; i < n; ++i) g.set(i, j, k, value(i, j, k));
    });
  for (auto& t : threads) t.join();
  std::size_t bad = 0;
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) bad += g.at(i, j, k) != value(i, j, k);
  return bad;
}

TEST(SdfBricks, ThreadsSettingOneBrickAtOnceLoseNothing) {
  for (int round = 0; round < 20; ++round) {
    SdfGrid g = makeGridAt(Eigen::Vector3d::Zero(), 1.0, Eigen::Vector3i(16, 16, 16), 3.0f);
    ASSERT_EQ(writeRowsInFourThreads(g, 16), 0u) << round;
    EXPECT_EQ(g.valueBricks(), 8u);
  }
}

// The triangles as position triples, sorted (vertex numbering may differ).
std::vector<std::array<float, 9>> triangleSet(const TriangleMesh& m) {
  std::vector<std::array<float, 9>> out;
  for (const Eigen::Vector3i& t : m.triangles) {
    std::array<float, 9> a;
    for (int c = 0; c < 3; ++c)
      for (int x = 0; x < 3; ++x) a[std::size_t(3 * c + x)] = m.vertices[t[c]][x];
    out.push_back(a);
  }
  std::sort(out.begin(), out.end());
  return out;
}

TEST(SdfBricks, SlabSurfaceIsTheWholeGridsSurface) {
  // Branching capsules: walls crossing slab planes at every angle.
  const std::vector<Capsule> capsules = {{{0, 0, -20}, {0, 0, 0}, 5},
                                         {{0, 0, 0}, {9, 2, 11}, 3.2},
                                         {{0, 0, 0}, {-8, -3, 9}, 2.7},
                                         {{-8, -3, 9}, {-12, 4, 16}, 1.6}};
  SdfGrid g = makeGrid({-17, -10, -26}, {15, 10, 21}, 0.37, 3.0f);
  rasterizeCapsuleUnion(capsules, g);
  const TriangleMesh whole = surfaceFromSdf(g, g.dims.z());
  ASSERT_GT(whole.triangles.size(), 5000u);
  const auto want = triangleSet(whole);
  for (int slab : {1, 2, 7, 8, 32}) {
    const TriangleMesh m = surfaceFromSdf(g, slab);
    EXPECT_EQ(m.vertices.size(), whole.vertices.size()) << slab;  // shared planes merged
    EXPECT_EQ(m.triangles.size(), whole.triangles.size()) << slab;
    EXPECT_TRUE(triangleSet(m) == want) << slab;
    // Closed: every edge in exactly two triangles, as in the whole pass.
    const auto openEdges = [](const TriangleMesh& mesh) {
      std::map<std::pair<int, int>, int> edges;
      for (const Eigen::Vector3i& t : mesh.triangles)
        for (int e = 0; e < 3; ++e) {
          const int a = t[e], b = t[(e + 1) % 3];
          ++edges[{std::min(a, b), std::max(a, b)}];
        }
      std::size_t open = 0;
      for (const auto& [e, n] : edges) open += n != 2;
      return open;
    };
    EXPECT_EQ(openEdges(m), openEdges(whole)) << slab;
  }
  // The slabs run on the pool's threads, appended in slab order: the same
  // mesh (vertex and triangle arrays, not only sets) for any thread count.
  const TriangleMesh one = [&] {
    setDefaultThreads(1);
    return surfaceFromSdf(g, 7);
  }();
  for (int threads : {2, 3, 5}) {
    setDefaultThreads(threads);
    const TriangleMesh m = surfaceFromSdf(g, 7);
    EXPECT_TRUE(m.vertices == one.vertices) << threads;
    EXPECT_TRUE(m.triangles == one.triangles) << threads;
    EXPECT_TRUE(m.normals == one.normals) << threads;
  }
  setDefaultThreads(0);
}

// Shared values (the anatomy cache's read-only mapping): read in place, a
// write copies the brick and leaves the memory as it was, copies of the
// grid share them, and the memory lives as long as a grid reads it.
TEST(SdfBricks, SharedValuesAreReadInPlaceAndCopiedOnWrite) {
  std::mt19937 rng(11);
  const Eigen::Vector3i dims(13, 16, 9);  // padding in x and z
  auto memory = std::make_shared<std::vector<float>>(3 * SdfGrid::kBrickVoxels);
  for (float& v : *memory) v = float(rng() % 1000) / 250 - 2;
  std::fill_n(memory->data() + 2 * SdfGrid::kBrickVoxels, SdfGrid::kBrickVoxels, 2.0f);  // +band
  const std::vector<float> before = *memory;
  std::weak_ptr<std::vector<float>> alive = memory;
  Dense d{dims, std::vector<float>(std::size_t(dims.prod()), 2.0f)};
  SdfGrid copy;
  {
    SdfGrid g = makeGridAt(Eigen::Vector3d(1, 2, 3), 0.5, dims, 2.0f);
    g.shareValues(memory, memory->data(), memory->data() + memory->size());
    const std::size_t shared[3] = {g.brickNumber(0, 0, 0), g.brickNumber(1, 1, 1),
                                   g.brickNumber(1, 0, 1)};
    for (int s = 0; s < 3; ++s) g.setShared(shared[s], memory->data() + s * SdfGrid::kBrickVoxels);
    memory.reset();  // the grid holds it now
    for (int k = 0; k < dims.z(); ++k)
      for (int j = 0; j < dims.y(); ++j)
        for (int i = 0; i < dims.x(); ++i) {
          const std::size_t b = g.brickNumber(i / 8, j / 8, k / 8);
          const int s = b == shared[0] ? 0 : b == shared[1] ? 1 : b == shared[2] ? 2 : -1;
          if (s < 0) continue;
          d.v[std::size_t(i + dims.x() * (j + dims.y() * k))] =
              before[std::size_t(s * SdfGrid::kBrickVoxels + (i & 7) + 8 * (j & 7) + 64 * (k & 7))];
        }
    EXPECT_EQ(g.valueBricks(), 3u);
    EXPECT_EQ(g.sharedBricks(), 3u);
    expectSame(d, g, rng, "shared");
    EXPECT_EQ(g.brickValues(shared[1]), alive.lock()->data() + SdfGrid::kBrickVoxels);  // in place
    // Writes: own copies, the memory unchanged.
    g.set(2, 3, 4, before[std::size_t(2 + 8 * 3 + 64 * 4)]);  // the same bits: stays shared
    EXPECT_EQ(g.sharedBricks(), 3u);
    g.set(2, 3, 4, 0.125f);
    d.v[std::size_t(2 + dims.x() * (3 + dims.y() * 4))] = 0.125f;
    EXPECT_EQ(g.sharedBricks(), 2u);
    EXPECT_EQ(g.valueBricks(), 3u);
    expectSame(d, g, rng, "written");
    EXPECT_TRUE(*alive.lock() == before);
    // prune: the all +band shared brick becomes a tile (nothing freed).
    g.prune();
    EXPECT_EQ(g.valueBricks(), 2u);
    EXPECT_EQ(g.sharedBricks(), 1u);
    expectSame(d, g, rng, "pruned");
    copy = g;  // shares the memory too
    EXPECT_EQ(copy.sharedBricks(), 1u);
    EXPECT_EQ(copy.brickValues(shared[1]), g.brickValues(shared[1]));
    EXPECT_NE(copy.brickValues(shared[0]), g.brickValues(shared[0]));  // own values: copied
  }
  ASSERT_FALSE(alive.expired());  // the copy reads it
  expectSame(d, copy, rng, "copy, original gone");
  SdfGrid moved = std::move(copy);
  expectSame(d, moved, rng, "moved");
  moved.reset();
  EXPECT_TRUE(alive.expired());
}

TEST(SdfBricks, ThreadsWritingOneSharedBrickLoseNothing) {
  for (int round = 0; round < 20; ++round) {
    auto memory = std::make_shared<std::vector<float>>(SdfGrid::kBrickVoxels, 0.5f);
    const std::vector<float> before = *memory;
    SdfGrid g = makeGridAt(Eigen::Vector3d::Zero(), 1.0, Eigen::Vector3i(8, 8, 8), 3.0f);
    g.shareValues(memory, memory->data(), memory->data() + memory->size());
    g.setShared(0, memory->data());
    ASSERT_EQ(writeRowsInFourThreads(g, 8), 0u) << round;
    EXPECT_EQ(g.sharedBricks(), 0u);
    EXPECT_TRUE(*memory == before);
  }
}

// The memory estimate's bricks hold every value brick the union's SDF
// gives the grid, and not many more (random trees of capsules, spacings).
TEST(CapsuleBandBricks, MarkEveryValueBrickOfTheUnion) {
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 12; ++trial) {
    std::vector<Capsule> capsules;
    Eigen::Vector3d p(0, 0, 0), lo = p, hi = p;
    for (int c = 0; c < 6; ++c) {
      const Eigen::Vector3d q = p + 9 * Eigen::Vector3d(u(rng), u(rng), u(rng));
      const double r = 0.5 + 2.5 * (u(rng) + 1) / 2;
      capsules.push_back({p, q, r});
      const Eigen::Vector3d rr = Eigen::Vector3d::Constant(r);
      lo = lo.cwiseMin(q - rr).cwiseMin(p - rr);
      hi = hi.cwiseMax(q + rr).cwiseMax(p + rr);
      p = c % 2 ? q : capsules.front().a;  // a chain and branches from the root
    }
    const double h = 0.3 + 0.1 * (trial % 4);
    const float band = trial % 3 == 0 ? 1.5f : 4.0f;
    SdfGrid g = makeGrid(lo, hi, h, band);
    const std::vector<std::uint8_t> near = capsuleBandBricks(capsules, g);
    ASSERT_EQ(near.size(), g.bricks());
    rasterizeCapsuleUnion(capsules, g);
    std::size_t missed = 0, marked = 0;
    for (std::size_t b = 0; b < g.bricks(); ++b) {
      missed += g.brickKind(b) == SdfGrid::Brick::kValues && !near[b];
      marked += near[b];
    }
    EXPECT_EQ(missed, 0u) << trial;
    EXPECT_GT(g.valueBricks(), 0u) << trial;
    EXPECT_LE(marked, 3 * g.valueBricks() + 8) << trial;
  }
}

}  // namespace
}  // namespace endoguide
