// The render setup kept with the anatomy (render/render_cache.h): the same
// pictures with and without it, and a file that is damaged, foreign, for
// another airway or with any index or range out of bounds never used.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>

#include "model/base/parallel_tasks.h"
#include "model/geometry/surface_from_sdf.h"
#include "render/airway_lod.h"
#include "render/gl_resources.h"
#include "render/render_cache.h"
#include "render/renderer.h"
#include "tests/unit/render_fixtures.h"

namespace endoguide {
namespace {

namespace fs = std::filesystem;

// A fresh cache folder, on for the test's lifetime.
struct CacheOn {
  fs::path dir;
  AnatomyCacheSettings before = anatomyCache();
  explicit CacheOn(const std::string& name) {
    dir = fs::temp_directory_path() /
          ("endoguide-render-cache-" + name + "-" + std::to_string(::getpid()));
    fs::remove_all(dir);
    AnatomyCacheSettings s;
    s.enabled = true;
    s.dir = dir;
    setAnatomyCache(s);
  }
  ~CacheOn() {
    setAnatomyCache(before);
    std::error_code ignored;
    fs::remove_all(dir, ignored);
  }
};

// An airway with an anatomy cache key of its own (as cachedAirway gives it).
Airway keyed(const Airway& a, const std::string& key) {
  Airway k = a;
  k.cacheKey = key;
  return k;
}

// Tip views along a few branches (the trachea, both main bronchi, deeper ones).
std::vector<Camera> cameras(const Airway& a) {
  std::vector<Camera> cams;
  const int n = int(a.centerline.branches.size());
  for (int b : {0, a.landmarks.mainBronchi[0], a.landmarks.mainBronchi[1], n / 3, n / 2, n - 1}) {
    const Branch& br = a.centerline.branches[b];
    if (br.points.size() < 2) continue;
    const Eigen::Vector3d p = br.points[0], q = br.points[1];
    cams.push_back(lookAt(p - 3 * (q - p).normalized(), q, defaultUp(q - p), 100));
  }
  return cams;
}

std::vector<cv::Mat> pictures(const RenderAirway& ra, const std::vector<Camera>& cams) {
  Renderer r(192, 192);
  Scene s;
  s.airway = &ra;
  std::vector<cv::Mat> out;
  for (const Camera& c : cams) {
    out.push_back(r.render(s, c, tipViewStyle()).color.clone());
    out.push_back(r.render(s, c, externalViewStyle()).color.clone());
  }
  return out;
}

void expectSameCells(const AirwayCells& a, const AirwayCells& b) {
  ASSERT_EQ(a.indices, b.indices);
  ASSERT_EQ(a.chunks.size(), b.chunks.size());
  for (std::size_t k = 0; k < a.chunks.size(); ++k) {
    EXPECT_EQ(a.chunks[k].cell, b.chunks[k].cell);
    EXPECT_EQ(a.chunks[k].firstIndex, b.chunks[k].firstIndex);
    EXPECT_EQ(a.chunks[k].indexCount, b.chunks[k].indexCount);
    EXPECT_TRUE(a.chunks[k].bounds.isApprox(b.chunks[k].bounds, 0.0f) ||
                (a.chunks[k].bounds.isEmpty() && b.chunks[k].bounds.isEmpty()));
  }
  EXPECT_EQ(a.cellFirstChunk, b.cellFirstChunk);
  ASSERT_EQ(a.portals.size(), b.portals.size());
  for (std::size_t p = 0; p < a.portals.size(); ++p) {
    EXPECT_EQ(a.portals[p].parent, b.portals[p].parent);
    EXPECT_EQ(a.portals[p].child, b.portals[p].child);
    EXPECT_EQ(a.portals[p].center, b.portals[p].center);
    EXPECT_EQ(a.portals[p].normal, b.portals[p].normal);
    EXPECT_EQ(a.portals[p].radius, b.portals[p].radius);
    EXPECT_EQ(a.portals[p].junction.min(), b.portals[p].junction.min());
    EXPECT_EQ(a.portals[p].junction.max(), b.portals[p].junction.max());
  }
  EXPECT_EQ(a.cellPortals, b.cellPortals);
}

// Built, stored, read back: the same cells, contours, coarse level and pixels as without the
// cache, for the production tree (1M triangles: with its coarse level).
TEST(RenderSetupCache, TheSamePicturesWithAndWithoutTheCache) {
  const Airway a = keyed(test::fullSizeRealTree(), "full-size real tree");
  const std::vector<Camera> cams = cameras(a);
  ASSERT_GE(cams.size(), 5u);
  const RenderAirway plain(a);  // the cache off
  EXPECT_FALSE(plain.fromCache());
  EXPECT_EQ(lastRenderCacheEvent().outcome, RenderCacheEvent::Off);
  ASSERT_TRUE(plain.gpu().lod) << "the coarse level is cached too";
  const std::vector<cv::Mat> want = pictures(plain, cams);

  const CacheOn cache("pictures");
  {
    const RenderAirway built(a);
    EXPECT_FALSE(built.fromCache());
    EXPECT_EQ(lastRenderCacheEvent().outcome, RenderCacheEvent::Missing);
    built.gpu();
    EXPECT_TRUE(lastRenderCacheEvent().stored);
    expectSameCells(built.cells(), plain.cells());
  }
  const RenderAirway hit(a);
  ASSERT_TRUE(hit.fromCache()) << lastRenderCacheEvent().reason;
  EXPECT_EQ(hit.cells().graph, &a.centerline);
  expectSameCells(hit.cells(), plain.cells());
  EXPECT_EQ(hit.contours(), plain.contours());
  const RenderAirway::Gpu& g = hit.gpu();
  EXPECT_TRUE(g.lod);
  EXPECT_EQ(g.lodSpacingMm, plain.gpu().lodSpacingMm);
  EXPECT_EQ(g.touching, plain.gpu().touching);
  expectSameCells(g.coarseCells, plain.gpu().coarseCells);
  const std::vector<cv::Mat> got = pictures(hit, cams);
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t i = 0; i < got.size(); ++i)
    EXPECT_EQ(cv::norm(got[i], want[i], cv::NORM_INF), 0) << "picture " << i;
}

// The setup built on 1 and 3 threads (triangleSlots, the coarse grid, the normals on the
// model's pool): the same file, byte for byte (cells, contours, both levels' vertex arrays).
TEST(RenderSetupCache, TheSetupIsTheSameForAnyThreadCount) {
  const Airway a = keyed(test::fullSizeRealTree(), "full-size real tree");
  const CacheOn cache("threads");
  std::vector<std::string> files;
  for (int threads : {1, 3}) {
    setDefaultThreads(threads);
    std::error_code ignored;
    fs::remove_all(cache.dir, ignored);
    const RenderAirway ra(a);
    ASSERT_FALSE(ra.fromCache());
    ASSERT_TRUE(ra.gpu().lod);
    ASSERT_TRUE(lastRenderCacheEvent().stored);
    std::ifstream in(lastRenderCacheEvent().file, std::ios::binary);
    files.emplace_back(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  setDefaultThreads(0);
  ASSERT_GT(files[0].size(), 1000000u);
  EXPECT_TRUE(files[0] == files[1]) << "the setup depends on the thread count";
}

// The small tree's setup with a coarse level made up from its every second voxel (it is
// below the level's triangle count) and its cells, as a file of `key`.
struct Small {
  Airway a = keyed(test::realTree(), "small tree");
  AirwayCells cells = partitionAirway(a.surface, a.centerline);
  std::vector<Eigen::Vector3f> contours = sliceContours(a.surface, 3.0);
  RenderAirway::Levels levels;
  Small() {
    levels.fine.own(std::vector<float>(kVertexFloats * a.surface.vertices.size(), 0.25f));
    SdfGrid c =
        makeGridAt(a.sdf.origin, 2 * a.sdf.spacing, (a.sdf.dims.array() + 1) / 2, a.sdf.band);
    for (int k = 0; k < c.dims.z(); ++k)
      for (int j = 0; j < c.dims.y(); ++j)
        for (int i = 0; i < c.dims.x(); ++i) c.set(i, j, k, a.sdf.at(2 * i, 2 * j, 2 * k));
    const TriangleMesh coarse = surfaceFromSdf(c);
    levels.coarseCells = partitionLike(cells, a.surface, coarse, a.centerline);
    levels.touching = touchingChunks(cells, 0.5f);
    levels.coarse.own(std::vector<float>(kVertexFloats * coarse.vertices.size(), 0.5f));
    levels.lod = true;
    levels.lodSpacingMm = 2;
  }
  std::string file() const { return encodeRenderSetup(a, "k", cells, contours, levels); }
  std::string decodeError(const std::string& bytes) const {
    try {
      decodeRenderSetup(bytes, a, "k", nullptr);
    } catch (const std::runtime_error& e) {
      return e.what();
    }
    return "";
  }
};

TEST(RenderSetupCache, AFileDecodesToWhatWasEncoded) {
  const Small s;
  const std::string bytes = s.file();
  const auto got = decodeRenderSetup(bytes, s.a, "k", nullptr);
  expectSameCells(got->cells, s.cells);
  EXPECT_EQ(got->contours, s.contours);
  EXPECT_EQ(got->levels->fine.owned, s.levels.fine.owned);
  EXPECT_EQ(got->levels->coarse.owned, s.levels.coarse.owned);
  EXPECT_EQ(got->levels->touching, s.levels.touching);
  expectSameCells(got->levels->coarseCells, s.levels.coarseCells);
  EXPECT_EQ(got->levels->lodSpacingMm, 2);
  // In place: the arrays point into the bytes.
  const auto inPlace = decodeRenderSetup(bytes, s.a, "k", std::make_shared<int>(0));
  EXPECT_GE(inPlace->levels->fine.data, reinterpret_cast<const float*>(bytes.data()));
  EXPECT_LT(inPlace->levels->fine.data,
            reinterpret_cast<const float*>(bytes.data() + bytes.size()));
  EXPECT_TRUE(inPlace->levels->fine.owned.empty());
}

// Every flipped byte and every short length is caught (checksums first), so is a longer file.
TEST(RenderSetupCache, DamagedFilesAreNeverUsed) {
  const Small s;
  const std::string good = s.file();
  ASSERT_EQ(s.decodeError(good), "");
  std::mt19937 rng(17);
  for (int i = 0; i < 400; ++i) {
    std::string bad = good;
    const std::size_t at = std::uniform_int_distribution<std::size_t>(0, bad.size() - 1)(rng);
    bad[at] = char(bad[at] ^ (1 << (i % 8)));
    EXPECT_NE(s.decodeError(bad), "") << "byte " << at;
  }
  for (std::size_t n = 0; n < good.size(); n += 1 + n / 3)
    EXPECT_NE(s.decodeError(good.substr(0, n)), "") << n << " bytes";
  EXPECT_NE(s.decodeError(good + std::string(8, '\0')), "");
}

// The file with its checksums made to hold again after random bytes of the body changed (what
// only a crafted file can be): decoded or refused, never read out of bounds (valgrind, ASan),
// and what decodes keeps every index in range.
TEST(RenderSetupCache, CraftedBodiesAreDecodedOrRefusedWithinBounds) {
  const Small s;
  const std::string good = s.file();
  std::size_t at = 8 + 4;
  std::uint64_t keySize;
  std::memcpy(&keySize, good.data() + at, 8);
  at += 8 + keySize + 8;  // the key, the fingerprint
  const std::size_t sizeAt = at, bodyAt = (at + 24 + 7) / 8 * 8;
  std::mt19937 rng(5);
  int refused = 0;
  for (int i = 0; i < 300; ++i) {
    std::string bad = good;
    for (int n = 0; n < 1 + i % 4; ++n) {
      const std::size_t k = std::uniform_int_distribution<std::size_t>(bodyAt, bad.size() - 1)(rng);
      bad[k] = char(std::uniform_int_distribution<int>(0, 255)(rng));
    }
    const std::uint64_t sums[2] = {xxh64(std::string_view(bad).substr(0, sizeAt + 8)),
                                   xxh64(std::string_view(bad).substr(bodyAt))};
    std::memcpy(&bad[sizeAt + 8], sums, 16);
    try {
      const auto got = decodeRenderSetup(bad, s.a, "k", nullptr);
      const std::size_t nv = s.a.surface.vertices.size();
      for (const std::uint32_t v : got->cells.indices) ASSERT_LT(v, nv);
      for (const AirwayChunk& c : got->cells.chunks)
        ASSERT_LE(std::size_t(c.firstIndex) + c.indexCount, got->cells.indices.size());
    } catch (const std::runtime_error&) {
      ++refused;
    }
  }
  EXPECT_GT(refused, 0);
}

// A file of another key, or for an airway changed since (its key kept), is not used.
TEST(RenderSetupCache, ForeignFilesAreNeverUsed) {
  const Small s;
  const std::string bytes = s.file();
  EXPECT_THROW(decodeRenderSetup(bytes, s.a, "another key", nullptr), std::runtime_error);
  Airway moved = s.a;
  moved.surface.vertices[7].x() += 1e-3f;
  EXPECT_THROW(decodeRenderSetup(bytes, moved, "k", nullptr), std::runtime_error);
  Airway thicker = s.a;
  thicker.centerline.branches[3].radii[0] *= 1.01;
  EXPECT_THROW(decodeRenderSetup(bytes, thicker, "k", nullptr), std::runtime_error);
}

// Files with intact checksums whose indices or ranges are out of bounds: each rejected by name.
TEST(RenderSetupCache, EveryIndexAndRangeIsChecked) {
  const int nv = int(test::realTree().surface.vertices.size());
  static const Small base;
  const auto expectRejected = [](const std::function<void(Small&)>& spoil, const char* what) {
    Small s = base;
    spoil(s);
    EXPECT_NE(s.decodeError(s.file()).find(what), std::string::npos)
        << what << ": " << s.decodeError(s.file());
  };
  expectRejected([&](Small& s) { s.cells.indices[5] = std::uint32_t(nv); }, "vertex index");
  expectRejected([](Small& s) { s.cells.indices.pop_back(); }, "whole triangles");
  expectRejected([](Small& s) { s.cells.chunks.back().indexCount += 3; }, "chunk range");
  expectRejected([](Small& s) { s.cells.chunks[1].firstIndex += 1; }, "chunk range");
  expectRejected([](Small& s) { s.cells.chunks[0].cell = -1; }, "chunk cell");
  expectRejected([](Small& s) { s.cells.chunks[0].cell = 1; }, "another cell's range");
  expectRejected([](Small& s) { s.cells.cellFirstChunk.back() -= 1; }, "first chunks");
  expectRejected([](Small& s) { s.cells.cellFirstChunk[1] = 1 << 20; }, "first chunks");
  expectRejected([](Small& s) { s.cells.cellFirstChunk[2] = -1; }, "first chunks");
  expectRejected([](Small& s) { s.cells.portals[0].child = 1 << 20; }, "portal cell");
  expectRejected([](Small& s) { s.cells.cellPortals[2].push_back(1 << 20); }, "cell portals");
  expectRejected([](Small& s) { s.contours.pop_back(); }, "contours");
  expectRejected([](Small& s) { s.levels.fine.own(std::vector<float>(30)); }, "mesh's vertices");
  expectRejected([](Small& s) { s.levels.coarse.own(std::vector<float>(30)); }, "vertex index");
  expectRejected([](Small& s) { s.levels.coarseCells.chunks.pop_back(); }, "fine chunks");
  expectRejected([](Small& s) { s.levels.coarseCells.chunks[4].cell += 1; }, "another cell");
  expectRejected([](Small& s) { s.levels.coarseCells.chunks[0].indexCount = 1u << 30; },
                 "chunk range");
  expectRejected([](Small& s) { s.levels.touching[0].push_back(-2); }, "touching");
  expectRejected([](Small& s) { s.levels.touching.pop_back(); }, "touching");
  expectRejected([](Small& s) { s.levels.lodSpacingMm = 0; }, "coarse spacing");
}

// Through RenderAirway: a damaged file is rebuilt and replaced, the cache off (--no-cache) or
// an Airway without a key (not from the anatomy cache) reads and writes nothing.
TEST(RenderSetupCache, ADamagedFileIsRebuiltAndTheCacheOffTouchesNothing) {
  const Airway a = keyed(test::realTree(), "small tree");
  {
    const RenderAirway off(a);
    off.gpu();
    EXPECT_EQ(lastRenderCacheEvent().outcome, RenderCacheEvent::Off);
    EXPECT_FALSE(lastRenderCacheEvent().stored);
  }
  const CacheOn cache("damaged");
  {
    const RenderAirway noKey(test::realTree());
    noKey.gpu();
    EXPECT_EQ(lastRenderCacheEvent().outcome, RenderCacheEvent::Off);
    EXPECT_FALSE(fs::exists(cache.dir));
  }
  fs::path file;
  {
    const RenderAirway built(a);
    built.gpu();
    file = lastRenderCacheEvent().file;
    ASSERT_TRUE(lastRenderCacheEvent().stored);
  }
  std::string bytes;
  {
    std::ifstream in(file, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  bytes[bytes.size() / 2] ^= 1;
  fs::remove(file);  // replaced by rename, never written in place
  {
    std::ofstream out(file, std::ios::binary);
    out << bytes;
  }
  {
    const RenderAirway rebuilt(a);
    EXPECT_FALSE(rebuilt.fromCache());
    EXPECT_EQ(lastRenderCacheEvent().outcome, RenderCacheEvent::Rejected);
    EXPECT_EQ(lastRenderCacheEvent().reason, "checksum mismatch");
    rebuilt.gpu();
    EXPECT_TRUE(lastRenderCacheEvent().stored);
  }
  const RenderAirway hit(a);
  EXPECT_TRUE(hit.fromCache()) << lastRenderCacheEvent().reason;
}

// The folder's bound counts the render setups with the Airways' files: storing one evicts the
// least recently used file beyond it (an older .airway here); one above the bound is not stored.
TEST(RenderSetupCache, BoundedWithTheAirwayFiles) {
  const Airway a = keyed(test::realTree(), "small tree");
  const CacheOn cache("bound");
  std::uint64_t size = 0;
  {
    const RenderAirway ra(a);
    ra.gpu();
    ASSERT_TRUE(lastRenderCacheEvent().stored);
    size = fs::file_size(lastRenderCacheEvent().file);
    fs::remove(lastRenderCacheEvent().file);
  }
  const fs::path old = cache.dir / "0123456789abcdef.airway";
  {
    std::ofstream out(old, std::ios::binary);
    out << std::string(100000, 'x');
  }
  fs::last_write_time(old, fs::file_time_type::clock::now() - std::chrono::hours(1));
  AnatomyCacheSettings s = anatomyCache();
  s.maxBytes = std::int64_t(size) + 99999;  // not both
  setAnatomyCache(s);
  {
    const RenderAirway ra(a);
    ra.gpu();
    EXPECT_TRUE(lastRenderCacheEvent().stored);
    EXPECT_TRUE(fs::exists(lastRenderCacheEvent().file));
    EXPECT_FALSE(fs::exists(old)) << "the older .airway file should have gone";
    fs::remove(lastRenderCacheEvent().file);
  }
  s.maxBytes = std::int64_t(size) - 1;
  setAnatomyCache(s);
  const RenderAirway ra(a);
  ra.gpu();
  EXPECT_FALSE(lastRenderCacheEvent().stored);
  EXPECT_FALSE(fs::exists(lastRenderCacheEvent().file));
}

}  // namespace
}  // namespace endoguide
