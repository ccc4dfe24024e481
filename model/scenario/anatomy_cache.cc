#include "model/scenario/anatomy_cache.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

#include "endoguide/version.h"
#include "model/anatomy/phantoms.h"
#include "model/base/asset_dir.h"
#include "model/base/atomic_file.h"
#include "model/base/byte_stream.h"
#include "model/base/error.h"
#include "model/base/resource_limits.h"
#include "model/ct/dicom/dicom_library.h"

namespace endoguide {

namespace fs = std::filesystem;

namespace {

std::mutex settingsMutex;
AnatomyCacheSettings settings;
thread_local AnatomyCacheEvent lastEvent;

constexpr char kMagic[8] = {'E', 'G', 'A', 'I', 'R', 'W', 'A', 'Y'};
// Bounds a file's sizes are checked against before anything is allocated.
constexpr std::uint64_t kMaxKeyBytes = 1 << 20;
constexpr std::uint64_t kMaxPayloadBytes = std::uint64_t(64) << 30;

// --- XXH64 ---------------------------------------------------------------
constexpr std::uint64_t P1 = 0x9E3779B185EBCA87ULL, P2 = 0xC2B2AE3D27D4EB4FULL,
                        P3 = 0x165667B19E3779F9ULL, P4 = 0x85EBCA77C2B2AE63ULL,
                        P5 = 0x27D4EB2F165667C5ULL;
inline std::uint64_t rotl(std::uint64_t x, int r) {
  return (x << r) | (x >> (64 - r));
}
inline std::uint64_t read64(const unsigned char* p) {
  std::uint64_t v;
  std::memcpy(&v, p, 8);
  return v;  // little-endian hosts (x86-64, arm64)
}
inline std::uint32_t read32(const unsigned char* p) {
  std::uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}
inline std::uint64_t round64(std::uint64_t acc, std::uint64_t input) {
  acc += input * P2;
  return rotl(acc, 31) * P1;
}
inline std::uint64_t merge64(std::uint64_t acc, std::uint64_t v) {
  acc ^= round64(0, v);
  return acc * P1 + P4;
}

// --- the payload ------------------------------------------------------------
// 3-vectors as three doubles.
struct Out : ByteWriter {
  void v3(const Eigen::Vector3d& v) {
    for (int i = 0; i < 3; ++i) pod(v[i]);
  }
};
struct In : ByteReader {
  Eigen::Vector3d v3() {
    Eigen::Vector3d v;
    for (int i = 0; i < 3; ++i) v[i] = pod<double>();
    return v;
  }
};

// The SDF: its lattice, then one byte per brick (SdfGrid's order): 0 = a
// +band tile, 1 = a -band tile, 2 = values. The values (512 floats a brick,
// padding too) go to their own section of the file, stored as they are
// (distances do not compress), read in place.
enum BrickKind : std::uint8_t { kPlus = 0, kMinus = 1, kValues = 2 };
constexpr std::size_t kBrickFloats = SdfGrid::kBrickVoxels;

// `bricks`: the value bricks' values in file order (the grid's own memory).
void writeSdf(Out& out, std::vector<const float*>& bricks, const SdfGrid& g) {
  out.v3(g.origin);
  out.pod(g.spacing);
  for (int i = 0; i < 3; ++i) out.pod(std::int32_t(g.dims[i]));
  std::string kinds(g.bricks(), '\0');
  std::size_t valueBricks = 0;
  for (std::size_t b = 0; b < g.bricks(); ++b) {
    const SdfGrid::Brick k = g.brickKind(b);
    kinds[b] = char(k == SdfGrid::Brick::kPlus    ? kPlus
                    : k == SdfGrid::Brick::kMinus ? kMinus
                                                  : kValues);
    valueBricks += k == SdfGrid::Brick::kValues;
  }
  bricks.reserve(valueBricks);
  for (std::size_t b = 0; b < g.bricks(); ++b)
    if (kinds[b] == char(kValues)) bricks.push_back(g.brickValues(b));
  out.pod(std::uint64_t(kinds.size()));
  out.s.append(kinds);
}

// The lattice and the bricks' kinds (checked against the grid's n voxels and
// the literals' count); the values are filled in later (applyBricks).
struct SdfBricks {
  Eigen::Vector3d origin;
  double spacing = 1;
  Eigen::Vector3i dims;
  std::string kinds;
};

SdfBricks readSdf(In& in, std::uint64_t n, std::uint64_t literalCount) {
  SdfBricks r;
  r.origin = in.v3();
  r.spacing = in.pod<double>();
  for (int i = 0; i < 3; ++i) r.dims[i] = in.pod<std::int32_t>();
  if (r.dims.minCoeff() < 0 || n != std::uint64_t(r.dims.cast<std::int64_t>().prod()))
    badBytes("SDF dims and value count disagree");
  if (!(r.spacing > 0) || !std::isfinite(r.spacing)) badBytes("SDF spacing not > 0");
  const auto count = in.pod<std::uint64_t>();
  const Eigen::Vector3i bdims = (r.dims.array() + SdfGrid::kBrickMask) / SdfGrid::kBrick;
  if (count != std::uint64_t(bdims.cast<std::int64_t>().prod()))
    badBytes("SDF brick count disagrees");
  in.need(count);
  r.kinds.assign(in.s.substr(in.pos, count));
  in.pos += count;
  std::uint64_t values = 0;
  for (const char k : r.kinds) {
    if (std::uint8_t(k) > kValues) badBytes("bad SDF brick kind");
    values += std::uint8_t(k) == kValues;
  }
  if (values * kBrickFloats != literalCount) badBytes("SDF literal count does not match");
  return r;
}

// The bricks' tiles and values into `grid` (every brick a +band tile); the
// values read in order from `lit`. `keeper` (not null): lit lies in memory
// it holds alive (the file's read-only mapping), which the value bricks then
// read in place, copied only on a write; else they are copied.
void applyBricks(const std::string& kinds, SdfGrid& grid, const char* lit, std::size_t litBytes,
                 std::shared_ptr<const void> keeper) {
  const auto* values = reinterpret_cast<const float*>(lit);
  const bool shared = keeper != nullptr;
  if (shared) grid.shareValues(std::move(keeper), values, values + litBytes / 4);
  for (std::size_t b = 0; b < kinds.size(); ++b) {
    if (std::uint8_t(kinds[b]) == kMinus) {
      grid.setTile(b, true);
    } else if (std::uint8_t(kinds[b]) == kValues) {
      if (shared)
        grid.setShared(b, values);
      else
        std::memcpy(grid.brickForWrite(b), values, kBrickFloats * 4);
      values += kBrickFloats;
    }
  }
}

void writeGraph(Out& out, const CenterlineGraph& g) {
  out.pod(std::uint64_t(g.branches.size()));
  for (const Branch& b : g.branches) {
    out.pod(std::int32_t(b.id));
    out.pod(std::int32_t(b.parent));
    out.array(b.children);
    out.pod(std::int32_t(b.generation));
    out.pod(std::int32_t(b.lobe));
    out.pod(std::int32_t(b.segment));
    out.array(b.points);
    out.array(b.radii);
  }
}

CenterlineGraph readGraph(In& in) {
  CenterlineGraph g;
  const auto n = in.pod<std::uint64_t>();
  if (n > in.s.size() - in.pos) badBytes("payload truncated (branches)");
  g.branches.resize(n);
  for (Branch& b : g.branches) {
    b.id = in.pod<std::int32_t>();
    b.parent = in.pod<std::int32_t>();
    b.children = in.array<int>();
    b.generation = in.pod<std::int32_t>();
    b.lobe = in.pod<std::int32_t>();
    b.segment = in.pod<std::int32_t>();
    b.points = in.array<Eigen::Vector3d>();
    b.radii = in.array<double>();
    if (b.radii.size() != b.points.size()) badBytes("branch points and radii disagree");
    if (b.parent < -1 || b.parent >= std::int64_t(n)) badBytes("branch parent out of range");
    for (int c : b.children)
      if (c < 0 || c >= std::int64_t(n)) badBytes("branch child out of range");
  }
  return g;
}

void writeLandmarks(Out& out, const Landmarks& l) {
  out.v3(l.entry);
  out.v3(l.tracheaAxis);
  out.v3(l.carina);
  out.v3(l.carinaRidge);
  out.pod(std::int32_t(l.trachea));
  out.pod(std::uint8_t(l.hasCarina));
  for (int i = 0; i < 2; ++i) out.pod(std::int32_t(l.mainBronchi[i]));
  for (int i = 0; i < 2; ++i) out.v3(l.mainBronchusDirection[i]);
}

Landmarks readLandmarks(In& in) {
  Landmarks l;
  l.entry = in.v3();
  l.tracheaAxis = in.v3();
  l.carina = in.v3();
  l.carinaRidge = in.v3();
  l.trachea = in.pod<std::int32_t>();
  const auto has = in.pod<std::uint8_t>();
  if (has > 1) badBytes("bad landmark flag");
  l.hasCarina = has == 1;
  for (int i = 0; i < 2; ++i) l.mainBronchi[i] = in.pod<std::int32_t>();
  for (int i = 0; i < 2; ++i) l.mainBronchusDirection[i] = in.v3();
  return l;
}

void writeMesh(Out& out, const TriangleMesh& m) {
  out.array(m.vertices);
  out.array(m.normals);
  out.array(m.triangles);
}

TriangleMesh readMesh(In& in) {
  TriangleMesh m;
  m.vertices = in.array<Eigen::Vector3f>();
  m.normals = in.array<Eigen::Vector3f>();
  m.triangles = in.array<Eigen::Vector3i>();
  if (!m.normals.empty() && m.normals.size() != m.vertices.size())
    badBytes("mesh normals and vertices disagree");
  const int nv = int(m.vertices.size());
  for (const auto& t : m.triangles)
    if (t.minCoeff() < 0 || t.maxCoeff() >= nv) badBytes("mesh triangle index out of range");
  return m;
}

void writeProximal(Out& out, const ProximalExtension& e) {
  out.v3(e.cut);
  out.v3(e.reference);
  out.v3(e.axis);
  out.pod(e.radius);
  out.pod(e.lengthMm);
  out.pod(e.sourceTracheaMm);
}

ProximalExtension readProximal(In& in) {
  ProximalExtension e;
  e.cut = in.v3();
  e.reference = in.v3();
  e.axis = in.v3();
  e.radius = in.pod<double>();
  e.lengthMm = in.pod<double>();
  e.sourceTracheaMm = in.pod<double>();
  return e;
}

std::string hex16(std::uint64_t v) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

double msSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// The folder's cache files beyond maxBytes go, least recently used first;
// `keep` (the file just written) last of all.
void evict(const fs::path& dir, std::int64_t maxBytes, const fs::path& keep) {
  struct Entry {
    fs::file_time_type time;
    std::int64_t size;
    fs::path path;
  };
  std::vector<Entry> entries;
  std::int64_t total = 0;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    if (it->path().extension() != ".airway" && it->path().extension() != ".render") continue;
    std::error_code e1, e2;
    const auto size = std::int64_t(it->file_size(e1));
    const auto time = it->last_write_time(e2);
    if (e1 || e2) continue;  // gone meanwhile (another process evicting)
    entries.push_back({it->path() == keep ? fs::file_time_type::max() : time, size, it->path()});
    total += size;
  }
  std::sort(entries.begin(), entries.end(),
            [](const Entry& a, const Entry& b) { return a.time < b.time; });
  for (const Entry& e : entries) {
    if (total <= maxBytes) break;
    std::error_code ignored;
    fs::remove(e.path, ignored);
    total -= e.size;
  }
}

// Writes bytes to path through a temp file beside it (removed on failure);
// false if anything fails. Not a run output: a failed run keeps its cache.
bool storeFile(const fs::path& path, const std::function<void(std::ostream&)>& write) {
  std::error_code ec;
  fs::create_directories(path.parent_path(), ec);
  if (ec) return false;
  removeStaleTemps(path.parent_path());
  // A name of its own per write (threads of one process share the pid):
  // .<hash>-<n>.tmp<pid>.airway (or .render), which removeStaleTemps knows.
  static std::atomic<unsigned> counter{0};
  const fs::path tmp =
      atomicTempPath(path.parent_path() / (path.stem().string() + "-" + std::to_string(counter++) +
                                           path.extension().string()));
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    write(out);
    out.close();
    if (!out) {
      fs::remove(tmp, ec);
      return false;
    }
  }
  fs::rename(tmp, path, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    return false;
  }
  return true;
}

// A file's size and modification time, "unknown" if it cannot be seen.
std::string fileIdentity(const char* path) {
  struct stat st {};
  if (::stat(path, &st) != 0) return "unknown";
  return std::to_string(st.st_size) + "@" + std::to_string(st.st_mtim.tv_sec) + "." +
         std::to_string(st.st_mtim.tv_nsec);
}

std::string programIdentity() {
  // The running program's size and modification time: a rebuild (a
  // developer's, between version numbers) changes them. The DICOM module
  // (model/ct/dicom/, loaded on first use) reads CTs too: a rebuild of it
  // alone leaves the executable as it was.
  std::string exe = fileIdentity("/proc/self/exe");
  try {
    for (const fs::path& p : installedCandidates(fs::path("lib") / "endoguide" / kDicomModule))
      if (std::error_code ec; fs::exists(p, ec)) {
        exe += "+" + fileIdentity(p.c_str());
        break;
      }
  } catch (const std::exception&) {
  }
  std::string atlas = "none";
  try {
    atlas = contentHash(builtinTreePath());
  } catch (const std::exception&) {
  }
  return "{\"format\":" + std::to_string(kAnatomyCacheFormat) + ",\"version\":\"" + kVersion +
         "\",\"program\":\"" + exe + "\",\"atlas\":\"" + atlas + "\"}";
}

}  // namespace

// Mapped with MAP_POPULATE (one call maps it all). Cache files are replaced
// by rename and removed by unlink, never truncated or written in place, so
// the mapping stays whole and unchanged (the old inode lives on) for as long
// as it lives (an Airway's SDF reads its value bricks from it).
MappedCacheFile::MappedCacheFile(const fs::path& path) : data_(MAP_FAILED) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return;
  struct stat st {};
  if (::fstat(fd, &st) == 0 && S_ISREG(st.st_mode) && st.st_size > 0) {
    size_ = std::size_t(st.st_size);
    data_ = ::mmap(nullptr, size_, PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, 0);
  }
  ::close(fd);
}

MappedCacheFile::~MappedCacheFile() {
  if (data_ != MAP_FAILED) ::munmap(data_, size_);
}

bool MappedCacheFile::ok() const {
  return data_ != MAP_FAILED;
}

std::string_view MappedCacheFile::bytes() const {
  return ok() ? std::string_view(static_cast<const char*>(data_), size_) : std::string_view();
}

fs::path cacheFileOf(const fs::path& dir, const std::string& key, const std::string& extension) {
  return dir / (hex16(xxh64(key)) + extension);
}

bool storeCacheFile(const AnatomyCacheSettings& s, const fs::path& file, std::uint64_t bytes,
                    const std::function<void(std::ostream&)>& write) {
  if (std::int64_t(bytes) > s.maxBytes || !storeFile(file, write)) return false;
  evict(s.dir, s.maxBytes, file);
  return true;
}

void touchCacheFile(const fs::path& file) {
  std::error_code ignored;
  fs::last_write_time(file, fs::file_time_type::clock::now(), ignored);
}

std::uint64_t xxh64(std::string_view bytes, std::uint64_t seed) {
  const auto* p = reinterpret_cast<const unsigned char*>(bytes.data());
  const std::size_t len = bytes.size();
  const unsigned char* const end = p + len;
  std::uint64_t h;
  if (len >= 32) {
    std::uint64_t v1 = seed + P1 + P2, v2 = seed + P2, v3 = seed, v4 = seed - P1;
    const unsigned char* const limit = end - 32;
    do {
      v1 = round64(v1, read64(p));
      v2 = round64(v2, read64(p + 8));
      v3 = round64(v3, read64(p + 16));
      v4 = round64(v4, read64(p + 24));
      p += 32;
    } while (p <= limit);
    h = rotl(v1, 1) + rotl(v2, 7) + rotl(v3, 12) + rotl(v4, 18);
    h = merge64(h, v1);
    h = merge64(h, v2);
    h = merge64(h, v3);
    h = merge64(h, v4);
  } else {
    h = seed + P5;
  }
  h += std::uint64_t(len);
  while (p + 8 <= end) {
    h ^= round64(0, read64(p));
    h = rotl(h, 27) * P1 + P4;
    p += 8;
  }
  if (p + 4 <= end) {
    h ^= std::uint64_t(read32(p)) * P1;
    h = rotl(h, 23) * P2 + P3;
    p += 4;
  }
  while (p < end) {
    h ^= std::uint64_t(*p) * P5;
    h = rotl(h, 11) * P1;
    ++p;
  }
  h ^= h >> 33;
  h *= P2;
  h ^= h >> 29;
  h *= P3;
  h ^= h >> 32;
  return h;
}

std::string contentHash(const fs::path& path) {
  // XXH64 over the XXH64s of 4 MiB blocks (a folder: of each file's name and hash).
  std::error_code ec;
  if (fs::is_directory(path, ec)) {
    std::vector<fs::path> files;
    for (fs::recursive_directory_iterator it(path, ec), end; !ec && it != end; it.increment(ec))
      if (it->is_regular_file()) files.push_back(it->path());
    if (ec) throw inputError(path.string(), 0, "cannot read folder: " + ec.message());
    std::sort(files.begin(), files.end());
    std::string all;
    for (const fs::path& f : files)
      all += fs::relative(f, path).generic_string() + "=" + contentHash(f) + "\n";
    return hex16(xxh64(all)) + ":" + std::to_string(files.size()) + "files";
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw inputError(path.string(), 0, "cannot read file");
  std::string block(std::size_t(4) << 20, '\0'), hashes;
  std::uint64_t total = 0;
  while (in) {
    in.read(block.data(), std::streamsize(block.size()));
    const auto n = std::size_t(in.gcount());
    if (n == 0) break;
    total += n;
    const std::uint64_t h = xxh64(std::string_view(block.data(), n));
    hashes.append(reinterpret_cast<const char*>(&h), 8);
  }
  if (in.bad()) throw inputError(path.string(), 0, "cannot read file");
  return hex16(xxh64(hashes)) + ":" + std::to_string(total);
}

void setAnatomyCache(const AnatomyCacheSettings& s) {
  const std::lock_guard lock(settingsMutex);
  settings = s;
}

AnatomyCacheSettings anatomyCache() {
  const std::lock_guard lock(settingsMutex);
  return settings;
}

fs::path defaultAnatomyCacheDir() {
  const char* xdg = std::getenv("XDG_CACHE_HOME");
  if (xdg && *xdg && fs::path(xdg).is_absolute()) return fs::path(xdg) / "endoguide";
  const char* home = std::getenv("HOME");
  if (home && *home) return fs::path(home) / ".cache" / "endoguide";
  return {};
}

AnatomyCacheEvent lastAnatomyCacheEvent() {
  return lastEvent;
}

std::string fullAnatomyCacheKey(const std::string& key) {
  static const std::string program = programIdentity();
  return program + "\n" + key;
}

fs::path anatomyCacheFile(const fs::path& dir, const std::string& key) {
  return dir / (hex16(xxh64(fullAnatomyCacheKey(key))) + ".airway");
}

// The file: a header (magic, format, key, the grid's voxel count, band and
// budget bytes, the sections' sizes) with its own XXH64, then the payload
// (as it is: source, SDF lattice and brick kinds, centerline, landmarks,
// surface, proximal extension and its note), zeros up to a multiple of
// kLiteralAlign bytes, then the SDF's value bricks as they are; the sections'
// checksum is the XXH64 of the XXH64s of (payload + zeros) and of each
// kChunkBytes of the value bricks (so two threads can check it).
namespace {

constexpr std::size_t kLiteralAlign = 4096;                // the value bricks start on a page
constexpr std::size_t kChunkBytes = std::size_t(4) << 20;  // checksum chunks of the bricks

std::uint64_t paddingBytes(std::uint64_t offset) {
  return (kLiteralAlign - offset % kLiteralAlign) % kLiteralAlign;
}

// The sections' checksum on `threads` threads (the calling one and the
// rest): `head`, then `litBytes` bytes of value bricks, chunk c of which
// `chunk(c, scratch)` gives (a view, maybe into the thread's scratch);
// `alsoRun` runs on the calling thread first, beside the others.
using ChunkSource = std::function<std::string_view(std::size_t chunk, std::string& scratch)>;
std::uint64_t sectionsSum(std::string_view head, std::uint64_t litBytes, const ChunkSource& chunk,
                          int threads, const std::function<void()>& alsoRun = {}) {
  const std::size_t chunks = std::size_t((litBytes + kChunkBytes - 1) / kChunkBytes);
  std::vector<std::uint64_t> sums(chunks + 1);
  std::atomic<std::size_t> next{0};
  const auto work = [&] {
    std::string scratch;
    for (std::size_t c; (c = next.fetch_add(1)) <= chunks;)
      sums[c] = c == 0 ? xxh64(head) : xxh64(chunk(c - 1, scratch));
  };
  std::vector<std::thread> helpers;
  for (int t = 1; t < threads && std::size_t(t) <= chunks; ++t) helpers.emplace_back(work);
  struct Join {
    std::vector<std::thread>& ts;
    ~Join() {
      for (std::thread& t : ts)
        if (t.joinable()) t.join();
    }
  } join{helpers};
  if (alsoRun) alsoRun();
  work();
  for (std::thread& t : helpers) t.join();
  return xxh64(std::string_view(reinterpret_cast<const char*>(sums.data()), sums.size() * 8));
}

// The file in two parts, written one after the other: header + payload +
// zeros, and the value bricks, read from the grid itself (no copy of them).
struct EncodedAirway {
  std::string head;
  std::vector<const float*> bricks;
  static constexpr std::size_t kBrickBytes = kBrickFloats * 4;
  std::uint64_t size() const { return head.size() + bricks.size() * kBrickBytes; }
  void writeBricks(std::ostream& out) const {
    for (const float* b : bricks)
      out.write(reinterpret_cast<const char*>(b), std::streamsize(kBrickBytes));
  }
  // Chunk c of the bricks' bytes (kChunkBytes is a whole number of bricks).
  std::string_view chunk(std::size_t c, std::string& scratch) const {
    constexpr std::size_t per = kChunkBytes / kBrickBytes;
    const std::size_t first = c * per, last = std::min(bricks.size(), first + per);
    scratch.resize((last - first) * kBrickBytes);
    for (std::size_t b = first; b < last; ++b)
      std::memcpy(scratch.data() + (b - first) * kBrickBytes, bricks[b], kBrickBytes);
    return scratch;
  }
};
static_assert(kChunkBytes % EncodedAirway::kBrickBytes == 0);

EncodedAirway encodeParts(const Airway& a, const std::string& fullKey) {
  Out payload;
  EncodedAirway e;
  payload.str(a.source);
  writeSdf(payload, e.bricks, a.sdf);
  writeGraph(payload, a.centerline);
  writeLandmarks(payload, a.landmarks);
  writeMesh(payload, a.surface);
  writeProximal(payload, a.proximal);
  payload.str(a.proximalNote);  // not buildMs: a timing (a hit sets it to the load's)

  // Stored as it is: zstd made it 25 -> 13.6 MB for the real tree, but its
  // decompression was most of a warm load (it held the load's critical path).
  std::string z = std::move(payload.s);

  Out file;
  file.s.append(kMagic, 8);
  file.pod(kAnatomyCacheFormat);
  file.str(fullKey);
  file.pod(std::uint64_t(a.sdf.voxels()));
  file.pod(a.sdf.band);
  file.pod(a.sdfBudgetBytes);
  file.pod(std::uint64_t(z.size()));
  file.pod(std::uint64_t(e.bricks.size() * kBrickFloats));
  file.pod(xxh64(file.s));  // the header
  z.append(paddingBytes(file.s.size() + 8 + z.size()), '\0');
  file.pod(sectionsSum(
      z, e.bricks.size() * EncodedAirway::kBrickBytes,
      [&](std::size_t c, std::string& scratch) { return e.chunk(c, scratch); },
      2));  // the sections
  file.s.append(z);
  e.head = std::move(file.s);
  return e;
}

}  // namespace

std::string encodeAirwayFile(const Airway& a, const std::string& fullKey) {
  const EncodedAirway e = encodeParts(a, fullKey);
  std::string file = e.head;
  file.reserve(std::size_t(e.size()));
  for (const float* b : e.bricks)
    file.append(reinterpret_cast<const char*>(b), EncodedAirway::kBrickBytes);
  return file;
}

namespace {

// decodeAirwayFile; `keeper` (not null): bytes lie in a read-only file
// mapping it holds alive, which the SDF's value bricks then read in place.
Airway decode(std::string_view bytes, const std::string& fullKey,
              std::shared_ptr<const void> keeper) {
  In head{{bytes}};
  if (bytes.size() < 8 || std::memcmp(bytes.data(), kMagic, 8) != 0) badBytes("not an Airway file");
  head.pos = 8;
  if (head.pod<std::uint32_t>() != kAnatomyCacheFormat) badBytes("another format");
  const auto keySize = head.pod<std::uint64_t>();
  if (keySize > kMaxKeyBytes) badBytes("key too long");
  head.pos -= 8;
  if (head.str() != fullKey) badBytes("another key (a foreign file)");
  const auto n = head.pod<std::uint64_t>();
  const auto band = head.pod<float>();
  const auto budgetBytes = head.pod<double>();
  const auto payloadBytes = head.pod<std::uint64_t>();
  const auto literalCount = head.pod<std::uint64_t>();
  const std::size_t headerEnd = head.pos;
  if (head.pod<std::uint64_t>() != xxh64(bytes.substr(0, headerEnd))) badBytes("header checksum");
  const auto sum = head.pod<std::uint64_t>();
  // Sizes are now the writer's: bounded before anything is allocated.
  if (n > std::uint64_t(kMaxSdfVoxels) || !std::isfinite(band) || payloadBytes > kMaxPayloadBytes ||
      payloadBytes > bytes.size() || literalCount / kBrickFloats > n || !(budgetBytes >= 0) ||
      !std::isfinite(budgetBytes))
    badBytes("sizes out of range");
  const std::uint64_t pad = paddingBytes(head.pos + payloadBytes);
  if (bytes.size() - head.pos != payloadBytes + pad + 4 * literalCount)
    badBytes("file length does not match (truncated or extended)");
  const std::string_view z = bytes.substr(head.pos, payloadBytes + pad);
  const std::string_view lit = bytes.substr(head.pos + payloadBytes + pad);

  // The checksum runs on two threads (this one joins in when the rest is
  // done); the parsing and the bricks run first beside it. Every read of the payload is bounded,
  // and a mismatch discards it all before anything is returned.
  Airway a;
  std::string failed;
  const auto parse = [&] {
    try {
      for (const char c : z.substr(payloadBytes))
        if (c != 0) badBytes("padding is not zeros");
      In in{{z.substr(0, payloadBytes)}};
      a.source = in.str();
      const SdfBricks sdf = readSdf(in, n, literalCount);
      a.centerline = readGraph(in);
      a.landmarks = readLandmarks(in);
      a.surface = readMesh(in);
      a.proximal = readProximal(in);
      a.proximalNote = in.str();
      if (in.pos != payloadBytes) badBytes("payload has trailing bytes");
      // The build refuses a grid beyond the memory budget (chooseSpacing): a
      // file is used only where the build would have passed (its estimate,
      // or every brick if it made none), else it builds (and fails as it
      // would have without the cache).
      const double need = budgetBytes > 0 ? budgetBytes : sdfBytesBound(sdf.dims.cast<double>());
      if (need > double(memoryBudget())) badBytes("grid above the memory budget");
      a.sdfBudgetBytes = budgetBytes;
      a.sdf = makeGridAt(sdf.origin, sdf.spacing, sdf.dims, band);
      applyBricks(sdf.kinds, a.sdf, lit.data(), lit.size(), std::move(keeper));
    } catch (const std::exception& e) {
      failed = e.what();
    }
  };
  const bool mapped = keeper != nullptr;  // (parse moves it into the grid)
  const std::uint64_t summed = sectionsSum(
      z, lit.size(),
      [&](std::size_t c, std::string&) { return lit.substr(c * kChunkBytes, kChunkBytes); }, 2,
      parse);
  if (!failed.empty()) badBytes(failed);
  if (summed != sum) badBytes("checksum mismatch");
  // The header and the payload are read: their pages (the bricks start on a
  // page of their own) leave this process's RSS (real tree: 13.5 MB).
  if (mapped) {
    const auto page = std::uintptr_t(sysconf(_SC_PAGESIZE));
    const auto from = std::uintptr_t(bytes.data()), to = std::uintptr_t(lit.data()) & ~(page - 1);
    if (from % page == 0 && to > from)
      ::madvise(reinterpret_cast<void*>(from), to - from, MADV_DONTNEED);
  }
  return a;
}

}  // namespace

Airway decodeAirwayFile(std::string_view bytes, const std::string& fullKey) {
  return decode(bytes, fullKey, nullptr);
}

Airway cachedAirway(const std::string& key, const std::function<Airway()>& build) {
  const AnatomyCacheSettings s = anatomyCache();
  lastEvent = {};
  if (!s.enabled || s.dir.empty()) return build();
  const auto t0 = std::chrono::steady_clock::now();
  const std::string fullKey = fullAnatomyCacheKey(key);
  const fs::path file = anatomyCacheFile(s.dir, key);
  AnatomyCacheEvent event;
  event.file = file;
  if (auto mapped = std::make_shared<const MappedCacheFile>(file); mapped->ok()) {
    try {
      const std::string_view bytes = mapped->bytes();
      Airway a = decode(bytes, fullKey, std::move(mapped));
      a.buildMs = msSince(t0);
      a.cacheKey = fullKey;
      touchCacheFile(file);  // recently used
      event.outcome = AnatomyCacheEvent::Hit;
      lastEvent = event;
      return a;
    } catch (const std::runtime_error& e) {
      event.outcome = AnatomyCacheEvent::Rebuilt;
      event.reason = e.what();
    }
  } else {
    std::error_code ec;  // a folder we may not look into (another user's) is no entry
    event.outcome = fs::exists(file, ec) ? AnatomyCacheEvent::Rebuilt : AnatomyCacheEvent::Built;
    if (event.outcome == AnatomyCacheEvent::Rebuilt) event.reason = "cannot be read (or empty)";
  }
  Airway a = build();
  a.cacheKey = fullKey;
  try {
    const EncodedAirway out = encodeParts(a, fullKey);
    const auto write = [&](std::ostream& o) {
      o.write(out.head.data(), std::streamsize(out.head.size()));
      out.writeBricks(o);
    };
    event.stored = storeCacheFile(s, file, out.size(), write);
  } catch (const std::exception&) {
    // A cache that cannot be written costs the next run a build, not this run.
  }
  lastEvent = event;
  return a;
}

}  // namespace endoguide
