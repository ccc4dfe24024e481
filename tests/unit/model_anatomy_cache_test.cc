// The anatomy cache (model/scenario/anatomy_cache.h, issue 17): identical
// Airways with and without it, keys that change with every source byte and
// parameter, files that are never trusted when damaged, two processes at once.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstring>
#include <fstream>
#include <random>
#include <sstream>

#include "model/anatomy/branch_table.h"
#include "model/anatomy/phantoms.h"
#include "model/base/error.h"
#include "model/base/resource_limits.h"
#include "model/ct/synthetic_ct.h"
#include "model/scenario/anatomy_cache.h"
#include "model/scenario/scenario.h"
#include "model_test_util.h"

namespace endoguide {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;

// Turns the cache on in `dir` for one test, off again after it.
struct CacheOn {
  explicit CacheOn(const fs::path& dir, std::int64_t maxBytes = kDefaultAnatomyCacheBytes) {
    AnatomyCacheSettings s;
    s.enabled = true;
    s.dir = dir;
    s.maxBytes = maxBytes;
    setAnatomyCache(s);
  }
  ~CacheOn() { setAnatomyCache({}); }
};

// The Airway as bytes (every field), buildMs set to 0: it is a timing.
std::string bytesOf(Airway a) {
  a.buildMs = 0;
  return encodeAirwayFile(a, "k");
}

std::string readAll(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void writeAll(const fs::path& p, const std::string& bytes) {
  std::ofstream(p, std::ios::binary | std::ios::trunc) << bytes;
}

// A small branch table (the simple format) and a scenario naming it.
struct TreeCase {
  TempDir dir;
  std::string tree, scenario;
  explicit TreeCase(const std::string& extra = "") {
    tree = dir.file("tree.csv",
                    "id,parent,radius_mm,x1,y1,z1,x2,y2,z2\n"
                    "1,-1,8,0,0,0,0,0,-60\n"
                    "2,1,5,0,0,-60,-25,0,-90\n"
                    "3,1,5.5,0,0,-60,25,0,-95\n");
    scenario = dir.file(
        "case.json", "{\"anatomy\": {\"tree\": \"tree.csv\", \"sdf_spacing_mm\": 1" + extra + "}}");
  }
};

Airway load(const std::string& scenario) {
  return loadScenarioAnatomy(readScenario(scenario));
}

TEST(AnatomyCache, Xxh64MatchesTheReference) {
  EXPECT_EQ(xxh64(""), 0xEF46DB3751D8E999ULL);
  EXPECT_EQ(xxh64("a"), 0xD24EC4F1A98C6E5BULL);
  EXPECT_EQ(xxh64("abc"), 0x44BC2CF5AD770999ULL);
  EXPECT_EQ(xxh64("Nobody inspects the spammish repetition"), 0xFBCEA83C8A378BF1ULL);
}

TEST(AnatomyCache, ContentHashSeesEveryByteAndTheLength) {
  TempDir dir;
  std::string bytes(9 << 20, 'x');  // three 4 MiB blocks
  const std::string f = (dir.path / "f").string();
  writeAll(f, bytes);
  const std::string h0 = contentHash(f);
  for (std::size_t at : {std::size_t(0), std::size_t(4) << 20, bytes.size() - 1}) {
    std::string b = bytes;
    b[at] = 'y';
    writeAll(f, b);
    EXPECT_NE(contentHash(f), h0) << at;
  }
  writeAll(f, bytes + "x");
  EXPECT_NE(contentHash(f), h0);
  writeAll(f, bytes);
  EXPECT_EQ(contentHash(f), h0);
  EXPECT_THROW(contentHash(dir.path / "missing"), InputError);
  // A folder: every file, by name.
  fs::create_directories(dir.path / "d");
  writeAll(dir.path / "d" / "a", "1");
  writeAll(dir.path / "d" / "b", "2");
  const std::string d0 = contentHash(dir.path / "d");
  fs::rename(dir.path / "d" / "b", dir.path / "d" / "c");
  EXPECT_NE(contentHash(dir.path / "d"), d0);
}

TEST(AnatomyCache, FileRoundTripKeepsEveryField) {
  AirwayOptions o;
  o.sdfSpacing = 1.5;
  const Airway a = lungPhantom(o);
  const std::string file = encodeAirwayFile(a, "key");
  const Airway b = decodeAirwayFile(file, "key");
  EXPECT_TRUE(encodeAirwayFile(b, "key") == file);  // bytes of every field
  EXPECT_TRUE(sameValues(a.sdf, b.sdf));
  EXPECT_EQ(a.sdf.valueBricks(), b.sdf.valueBricks());  // tiles stay tiles
  EXPECT_EQ(a.sdf.dims, b.sdf.dims);
  EXPECT_EQ(a.sdf.origin, b.sdf.origin);
  EXPECT_EQ(a.centerline.branches.size(), b.centerline.branches.size());
  EXPECT_EQ(a.surface.triangles.size(), b.surface.triangles.size());
  EXPECT_EQ(a.landmarks.carinaRidge, b.landmarks.carinaRidge);
  EXPECT_EQ(a.proximal.reference, b.proximal.reference);
  EXPECT_EQ(a.proximalNote, b.proximalNote);
  EXPECT_EQ(a.source, b.source);
  // Mostly +-band: the file is far smaller than the dense grid (at 1.5 mm the
  // 8 mm band fills a quarter of the bricks), and about the bricks' values
  // plus the payload (not compressed: ~9.5 MiB here, mostly the surface).
  EXPECT_LT(file.size(), std::size_t(a.sdf.voxels()) * 4 / 2);
  EXPECT_LT(file.size(), a.sdf.valueBricks() * SdfGrid::kBrickVoxels * 4 + (12u << 20));
}

TEST(AnatomyCache, SdfBricksRoundTripAnyValuesBitForBit) {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 50; ++trial) {
    Airway a;
    const Eigen::Vector3i dims(1 + int(rng() % 19), 1 + int(rng() % 19), 1 + int(rng() % 19));
    a.sdf = makeGridAt(Eigen::Vector3d(0.5, -1, 2), 0.75, dims, 2.5f);
    // Mostly one kind per trial (whole bricks of +band or -band: tiles), some mixed.
    const unsigned mostly = rng() % 4;
    for (int k = 0; k < dims.z(); ++k)
      for (int j = 0; j < dims.y(); ++j)
        for (int i = 0; i < dims.x(); ++i) {
          const unsigned r = rng() % 24 < 20 ? mostly : rng() % 6;
          a.sdf.set(i, j, k,
                    r == 0   ? 2.5f
                    : r == 1 ? -2.5f
                    : r == 2 ? -0.0f
                    : r == 3 ? std::numeric_limits<float>::quiet_NaN()
                             : float(rng() % 1000) / 200 - 2.5f);
        }
    if (trial % 2) a.sdf.prune();
    const Airway b = decodeAirwayFile(encodeAirwayFile(a, "k"), "k");
    ASSERT_EQ(b.sdf.dims, dims);
    const std::vector<float> va = denseValues(a.sdf), vb = denseValues(b.sdf);
    EXPECT_EQ(std::memcmp(va.data(), vb.data(), va.size() * 4), 0) << trial;
    EXPECT_EQ(a.sdf.valueBricks(), b.sdf.valueBricks()) << trial;
  }
}

TEST(AnatomyCache, DamagedOrForeignFilesAreNeverTrusted) {
  TubeParameters p;
  p.length = 40;
  AirwayOptions o;
  o.sdfSpacing = 2;
  const std::string file = encodeAirwayFile(straightTube(p, o), "key");
  EXPECT_THROW(decodeAirwayFile(file, "another key"), std::runtime_error);
  EXPECT_THROW(decodeAirwayFile(file + "x", "key"), std::runtime_error);
  EXPECT_THROW(decodeAirwayFile("", "key"), std::runtime_error);
  for (std::size_t n = 0; n < file.size(); n += 1 + n / 8)  // every short length (sampled)
    EXPECT_THROW(decodeAirwayFile(std::string_view(file).substr(0, n), "key"), std::runtime_error)
        << n;
  std::mt19937 rng(5);
  for (int trial = 0; trial < 400; ++trial) {  // one flipped bit anywhere
    std::string bad = file;
    const std::size_t at = trial < 64 ? std::size_t(trial) : rng() % bad.size();
    bad[at] = char(bad[at] ^ (1 << (rng() % 8)));
    EXPECT_THROW(decodeAirwayFile(bad, "key"), std::runtime_error) << at;
  }
}

TEST(AnatomyCache, IdenticalAirwaysWithAndWithoutTheCache) {
  TreeCase c;
  const std::string uncached = bytesOf(load(c.scenario));
  EXPECT_EQ(lastAnatomyCacheEvent().outcome, AnatomyCacheEvent::Off);
  TempDir cache;
  CacheOn on(cache.path);
  const std::string built = bytesOf(load(c.scenario));
  EXPECT_EQ(lastAnatomyCacheEvent().outcome, AnatomyCacheEvent::Built);
  EXPECT_TRUE(lastAnatomyCacheEvent().stored);
  EXPECT_TRUE(fs::exists(lastAnatomyCacheEvent().file));
  const std::string loaded = bytesOf(load(c.scenario));
  EXPECT_EQ(lastAnatomyCacheEvent().outcome, AnatomyCacheEvent::Hit);
  EXPECT_TRUE(built == uncached);
  EXPECT_TRUE(loaded == uncached);
  // loadAnatomyFile: its own key, the same Airway.
  const std::string file = bytesOf(loadAnatomyFile(c.tree, {}, 0));
  EXPECT_EQ(lastAnatomyCacheEvent().outcome, AnatomyCacheEvent::Built);
  EXPECT_TRUE(bytesOf(loadAnatomyFile(c.tree, {}, 0)) == file);
  EXPECT_EQ(lastAnatomyCacheEvent().outcome, AnatomyCacheEvent::Hit);
}

TEST(AnatomyCache, EverySourceByteAndParameterIsInTheKey) {
  TreeCase c;
  TempDir cache;
  CacheOn on(cache.path);
  const std::string first = bytesOf(load(c.scenario));
  const std::string csv = readAll(c.tree);
  // One byte of the source: the 8 mm trachea radius becomes 9 mm.
  std::string changed = csv;
  changed[csv.find("-1,8,") + 3] = '9';
  writeAll(c.tree, changed);
  const std::string second = bytesOf(load(c.scenario));
  EXPECT_EQ(lastAnatomyCacheEvent().outcome, AnatomyCacheEvent::Built);
  EXPECT_TRUE(second != first);
  writeAll(c.tree, csv);
  EXPECT_TRUE(bytesOf(load(c.scenario)) == first);
  EXPECT_EQ(lastAnatomyCacheEvent().outcome, AnatomyCacheEvent::Hit);
  // Parameters of the scenario, of the caller (options, scale).
  for (const std::string& extra :
       {std::string(", \"scale\": 1.1"), std::string(", \"reference_above_carina_mm\": 90"),
        std::string(", \"entry_mm\": [0, 0, -5]")}) {
    TreeCase d(extra);
    load(d.scenario);
    EXPECT_EQ(lastAnatomyCacheEvent().outcome, AnatomyCacheEvent::Built) << extra;
  }
  AirwayOptions noSurface;
  noSurface.buildSurface = false;
  loadScenarioAnatomy(readScenario(c.scenario), noSurface);
  EXPECT_EQ(lastAnatomyCacheEvent().outcome, AnatomyCacheEvent::Built);
  loadScenarioAnatomy(readScenario(c.scenario), {}, 1.2);
  EXPECT_EQ(lastAnatomyCacheEvent().outcome, AnatomyCacheEvent::Built);
  // The planner's "breathing" does not change the Airway: a hit.
  TreeCase e(", \"breathing\": {}");
  fs::copy_file(c.tree, e.tree, fs::copy_options::overwrite_existing);
  load(e.scenario);
  EXPECT_EQ(lastAnatomyCacheEvent().outcome, AnatomyCacheEvent::Built);  // another folder
  load(e.scenario);
  EXPECT_EQ(lastAnatomyCacheEvent().outcome, AnatomyCacheEvent::Hit);
}

// A MetaImage CT with a detached data file: the data file's bytes are in the key.
TEST(AnatomyCache, ADetachedCtDataFileIsInTheKey) {
  SyntheticCtOptions o;
  o.spacing = 1.2;
  o.maxGeneration = 4;
  const CtVolume ct = makeSyntheticCt(readBranchTable(builtinTreePath()), o).ct;
  TempDir dir, cache;
  const std::string raw(reinterpret_cast<const char*>(ct.hu.data()), 2 * ct.hu.size());
  writeAll(dir.path / "ct.raw", raw);
  char header[512];
  std::snprintf(header, sizeof header,
                "ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = "
                "False\nTransformMatrix = 1 0 0 0 1 0 0 0 1\nOffset = %.17g %.17g %.17g\n"
                "ElementSpacing = %.17g %.17g %.17g\nDimSize = %d %d %d\nElementType = "
                "MET_SHORT\nElementDataFile = ct.raw\n",
                ct.origin.x(), ct.origin.y(), ct.origin.z(), ct.spacing.x(), ct.spacing.y(),
                ct.spacing.z(), ct.dims.x(), ct.dims.y(), ct.dims.z());
  const std::string mhd = dir.file("ct.mhd", header);
  CacheOn on(cache.path);
  const std::string first = bytesOf(loadAnatomyFile(mhd));
  EXPECT_EQ(lastAnatomyCacheEvent().outcome, AnatomyCacheEvent::Built);
  EXPECT_TRUE(bytesOf(loadAnatomyFile(mhd)) == first);
  EXPECT_EQ(lastAnatomyCacheEvent().outcome, AnatomyCacheEvent::Hit);
  std::string changed = raw;
  changed[raw.size() / 2] ^= 1;  // one voxel's HU, the header untouched
  writeAll(dir.path / "ct.raw", changed);
  loadAnatomyFile(mhd);
  EXPECT_EQ(lastAnatomyCacheEvent().outcome, AnatomyCacheEvent::Built);
}

TEST(AnatomyCache, PhantomParametersAreInTheKey) {
  TempDir dir, cache;
  CacheOn on(cache.path);
  const auto tube = [&](const std::string& params) {
    const std::string s = dir.file("t.json",
                                   "{\"anatomy\": {\"phantom\": \"straight\", "
                                   "\"sdf_spacing_mm\": 2" +
                                       params + "}}");
    return bytesOf(load(s));
  };
  const std::string a = tube(", \"length_mm\": 60");
  EXPECT_TRUE(tube(", \"length_mm\": 60") == a);
  EXPECT_EQ(lastAnatomyCacheEvent().outcome, AnatomyCacheEvent::Hit);
  EXPECT_TRUE(tube(", \"length_mm\": 61") != a);
  EXPECT_EQ(lastAnatomyCacheEvent().outcome, AnatomyCacheEvent::Built);
  EXPECT_TRUE(tube(", \"length_mm\": 60, \"radius_mm\": 9") != a);
  EXPECT_EQ(lastAnatomyCacheEvent().outcome, AnatomyCacheEvent::Built);
}

TEST(AnatomyCache, ACorruptFileIsRebuiltAndReplaced) {
  TreeCase c;
  TempDir cache;
  CacheOn on(cache.path);
  const std::string good = bytesOf(load(c.scenario));
  const fs::path file = lastAnatomyCacheEvent().file;
  const std::string stored = readAll(file);
  const std::vector<std::string> damaged = {
      "",
      stored.substr(0, stored.size() / 2),
      stored + "tail",
      "EGAIRWAY" + std::string(stored.size() - 8, '\0'),
      [&] {
        std::string s = stored;
        s[s.size() - 10] ^= 0x20;
        return s;
      }(),
      encodeAirwayFile(straightTube({}, AirwayOptions{}), "another key")};  // foreign
  for (const std::string& bytes : damaged) {
    writeAll(file, bytes);
    EXPECT_TRUE(bytesOf(load(c.scenario)) == good);
    EXPECT_EQ(lastAnatomyCacheEvent().outcome, AnatomyCacheEvent::Rebuilt);
    EXPECT_FALSE(lastAnatomyCacheEvent().reason.empty());
    EXPECT_TRUE(readAll(file) == stored);  // replaced by a good one
    EXPECT_TRUE(bytesOf(load(c.scenario)) == good);
    EXPECT_EQ(lastAnatomyCacheEvent().outcome, AnatomyCacheEvent::Hit);
  }
}

// A hit's value bricks are read in place from the file's mapping: they
// stay right when the file is replaced (rename) or removed meanwhile (the
// old inode lives on), and a write to the grid copies its brick, never the file.
TEST(AnatomyCache, AHitReadsTheFileInPlaceAndSurvivesItsReplacement) {
  TreeCase c;
  TempDir cache;
  CacheOn on(cache.path);
  const Airway built = load(c.scenario);
  const fs::path file = lastAnatomyCacheEvent().file;
  const std::string stored = readAll(file);
  Airway hit = load(c.scenario);
  ASSERT_EQ(lastAnatomyCacheEvent().outcome, AnatomyCacheEvent::Hit);
  ASSERT_GT(hit.sdf.valueBricks(), 0u);
  EXPECT_EQ(hit.sdf.sharedBricks(), hit.sdf.valueBricks());
  EXPECT_EQ(hit.sdfBudgetBytes, built.sdfBudgetBytes);
  EXPECT_GT(hit.sdfBudgetBytes, 0);
  const Airway second = load(c.scenario);  // another hit, while the first is alive
  // Replaced by another file (as a second process's write: a rename), then removed.
  const fs::path other = cache.path / "other.tmp";
  writeAll(other, encodeAirwayFile(straightTube({}, AirwayOptions{}), "x"));
  fs::rename(other, file);
  EXPECT_TRUE(sameValues(hit.sdf, built.sdf));
  fs::remove(file);
  EXPECT_TRUE(sameValues(hit.sdf, built.sdf));
  EXPECT_TRUE(bytesOf(hit) == bytesOf(built));
  // A write: the brick gets its own values; the other hit (the same file) is unchanged.
  const std::size_t shared = hit.sdf.sharedBricks();
  for (int k = 0; k < hit.sdf.dims.z(); ++k)
    for (int j = 0; j < hit.sdf.dims.y(); ++j)
      for (int i = 0; i < hit.sdf.dims.x(); ++i)
        if (hit.sdf.at(i, j, k) != hit.sdf.band && hit.sdf.at(i, j, k) != -hit.sdf.band) {
          const float v = hit.sdf.at(i, j, k) / 2 + 0.25f;  // another value
          hit.sdf.set(i, j, k, v);
          EXPECT_EQ(hit.sdf.at(i, j, k), v);
          EXPECT_EQ(hit.sdf.sharedBricks(), shared - 1);
          EXPECT_TRUE(sameValues(second.sdf, built.sdf));
          EXPECT_FALSE(sameValues(hit.sdf, built.sdf));
          return;
        }
  ADD_FAILURE() << "no value voxel";
}

TEST(AnatomyCache, BoundedLeastRecentlyUsedFirst) {
  TempDir dir, cache;
  const auto tube = [&](int length) {
    const std::string s = dir.file("t.json",
                                   "{\"anatomy\": {\"phantom\": \"straight\", "
                                   "\"sdf_spacing_mm\": 2, \"length_mm\": " +
                                       std::to_string(length) + "}}");
    load(s);
    return lastAnatomyCacheEvent().file;
  };
  std::int64_t one = 0;
  {
    CacheOn on(cache.path);
    one = std::int64_t(fs::file_size(tube(100)));
  }
  fs::remove_all(cache.path);
  CacheOn on(cache.path, one * 5 / 2);  // room for two
  const fs::path a = tube(100), b = tube(101);
  // a used again (its time is older than b's by then, so it is touched)
  fs::last_write_time(a, fs::file_time_type::clock::now() - std::chrono::hours(2));
  fs::last_write_time(b, fs::file_time_type::clock::now() - std::chrono::hours(1));
  tube(100);
  EXPECT_EQ(lastAnatomyCacheEvent().outcome, AnatomyCacheEvent::Hit);
  const fs::path c = tube(102);
  EXPECT_TRUE(fs::exists(a));
  EXPECT_FALSE(fs::exists(b));  // least recently used
  EXPECT_TRUE(fs::exists(c));
  std::int64_t total = 0;
  for (const auto& e : fs::directory_iterator(cache.path)) total += std::int64_t(e.file_size());
  EXPECT_LE(total, one * 5 / 2);
  // Nothing beyond the bound is ever stored.
  CacheOn tiny(cache.path, 100);
  tube(103);
  EXPECT_FALSE(lastAnatomyCacheEvent().stored);
  EXPECT_FALSE(fs::exists(lastAnatomyCacheEvent().file));
}

TEST(AnatomyCache, AnUnwritableCacheCostsABuildNotTheRun) {
  TreeCase c;
  TempDir dir;
  const fs::path notAFolder = dir.file("file", "x");
  CacheOn on(fs::path(notAFolder) / "cache");
  const std::string a = bytesOf(load(c.scenario));
  EXPECT_EQ(lastAnatomyCacheEvent().outcome, AnatomyCacheEvent::Built);
  EXPECT_FALSE(lastAnatomyCacheEvent().stored);
  EXPECT_TRUE(bytesOf(load(c.scenario)) == a);
}

TEST(AnatomyCache, TheMemoryBudgetRefusesWhatTheBuildWould) {
  TreeCase c;
  TempDir cache;
  CacheOn on(cache.path);
  load(c.scenario);
  load(c.scenario);
  ASSERT_EQ(lastAnatomyCacheEvent().outcome, AnatomyCacheEvent::Hit);
  const std::int64_t budget = memoryBudget();
  setMemoryBudget(1 << 16);  // 64 kB: the build refuses the grid
  std::string withCache, without;
  try {
    load(c.scenario);
  } catch (const InputError& e) {
    withCache = e.what();
  }
  {
    const AnatomyCacheSettings s = anatomyCache();
    setAnatomyCache({});
    try {
      load(c.scenario);
    } catch (const InputError& e) {
      without = e.what();
    }
    setAnatomyCache(s);
  }
  setMemoryBudget(budget);
  EXPECT_FALSE(without.empty());
  EXPECT_EQ(withCache, without);
  load(c.scenario);
  EXPECT_EQ(lastAnatomyCacheEvent().outcome, AnatomyCacheEvent::Hit);  // the file stayed
}

// The child of TwoProcessesAtOnce: this test binary again (exec, not a bare
// fork: no threads are started after a fork of a threaded process, which
// TSan refuses), told by the environment what to load and expect.
constexpr const char* kChildVar = "ENDOGUIDE_CACHE_TEST_CHILD";  // scenario|cache dir|hash

int runChild(const std::string& spec) {
  const auto bar1 = spec.find('|'), bar2 = spec.rfind('|');
  try {
    CacheOn on(spec.substr(bar1 + 1, bar2 - bar1 - 1));
    const std::string b = bytesOf(load(spec.substr(0, bar1)));
    return std::to_string(xxh64(b)) == spec.substr(bar2 + 1) ? 0 : 1;
  } catch (...) {
    return 2;
  }
}

pid_t spawnChild(const std::string& spec) {
  std::vector<std::string> env;
  // Not gtest's sharding either (CI runs shards): the child must run this test.
  for (char** e = environ; *e; ++e)
    if (std::strncmp(*e, kChildVar, std::strlen(kChildVar)) != 0 &&
        std::strncmp(*e, "GTEST_SHARD_INDEX=", 18) != 0 &&
        std::strncmp(*e, "GTEST_TOTAL_SHARDS=", 19) != 0)
      env.emplace_back(*e);
  env.push_back(std::string(kChildVar) + "=" + spec);
  std::vector<char*> envp;
  for (auto& e : env) envp.push_back(e.data());
  envp.push_back(nullptr);
  std::string exe = "/proc/self/exe", filter = "--gtest_filter=AnatomyCache.TwoProcessesAtOnce";
  char* argv[] = {exe.data(), filter.data(), nullptr};
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  pid_t pid = -1;
  if (posix_spawn(&pid, exe.c_str(), &actions, nullptr, argv, envp.data()) != 0) pid = -1;
  posix_spawn_file_actions_destroy(&actions);
  return pid;
}

TEST(AnatomyCache, TwoProcessesAtOnce) {
  if (const char* spec = std::getenv(kChildVar)) std::_Exit(runChild(spec));
  TreeCase c;
  TempDir cache;
  const std::string expected = std::to_string(xxh64(bytesOf(load(c.scenario))));  // uncached
  const std::string spec = c.scenario + "|" + cache.path.string() + "|" + expected;
  CacheOn on(cache.path);
  // Rounds of two processes loading the same key into an empty, then a full
  // cache: each must get the uncached Airway, the file must be intact.
  for (int round = 0; round < 4; ++round) {
    if (round % 2 == 0) fs::remove_all(cache.path);
    std::vector<pid_t> children;
    for (int k = 0; k < 2; ++k) {
      const pid_t pid = spawnChild(spec);
      ASSERT_GT(pid, 0);
      children.push_back(pid);
    }
    for (const pid_t pid : children) {
      int status = 0;
      ASSERT_EQ(waitpid(pid, &status, 0), pid);
      EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "round " << round;
    }
    load(c.scenario);
    EXPECT_EQ(lastAnatomyCacheEvent().outcome, AnatomyCacheEvent::Hit) << round;
    int files = 0;
    for (const auto& e : fs::directory_iterator(cache.path)) {
      ++files;
      EXPECT_EQ(e.path().extension(), ".airway") << e.path();  // no temp left behind
    }
    EXPECT_EQ(files, 1);
  }
}

}  // namespace
}  // namespace endoguide
