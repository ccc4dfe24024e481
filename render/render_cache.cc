#include "render/render_cache.h"

#include <cmath>
#include <cstring>
#include <ostream>
#include <stdexcept>
#include <type_traits>

#include "model/base/byte_stream.h"

namespace endoguide {

namespace {

thread_local RenderCacheEvent lastEvent;

constexpr char kMagic[8] = {'E', 'G', 'R', 'E', 'N', 'D', 'E', 'R'};
constexpr std::uint64_t kMaxKeyBytes = 1 << 20;

// Fixed-layout records of the cells' structures (no padding, no Eigen types).
struct ChunkRecord {
  std::int32_t cell;
  std::uint32_t firstIndex, indexCount;
  float lo[3], hi[3];
};
struct PortalRecord {
  std::int32_t parent, child;
  double center[3], normal[3], radius;
  float lo[3], hi[3];
};
static_assert(sizeof(ChunkRecord) == 36 && sizeof(PortalRecord) == 88);
static_assert(sizeof(Eigen::Vector3f) == 12 && sizeof(Eigen::Vector3d) == 24);

ChunkRecord record(const AirwayChunk& c) {
  ChunkRecord r{c.cell, c.firstIndex, c.indexCount, {}, {}};
  for (int i = 0; i < 3; ++i) r.lo[i] = c.bounds.min()[i], r.hi[i] = c.bounds.max()[i];
  return r;
}

PortalRecord record(const Portal& p) {
  PortalRecord r{p.parent, p.child, {}, {}, p.radius, {}, {}};
  for (int i = 0; i < 3; ++i) {
    r.center[i] = p.center[i], r.normal[i] = p.normal[i];
    r.lo[i] = p.junction.min()[i], r.hi[i] = p.junction.max()[i];
  }
  return r;
}

// The body: each array a count (u64), zeros to 8 bytes, its values, zeros to 8 bytes.
struct Out : ByteWriter {
  template <class T>
  void array(const T* data, std::size_t n) {
    align();
    ByteWriter::array(data, n);
    align();
  }
  template <class T>
  void array(const std::vector<T>& v) {
    array(v.data(), v.size());
  }
  void lists(const std::vector<std::vector<int>>& v) {  // offsets, then the values
    std::vector<std::uint32_t> first(v.size() + 1, 0);
    std::vector<std::int32_t> all;
    for (std::size_t i = 0; i < v.size(); ++i) {
      all.insert(all.end(), v[i].begin(), v[i].end());
      first[i + 1] = std::uint32_t(all.size());
    }
    array(first);
    array(all);
  }
  void chunks(const std::vector<AirwayChunk>& chunks) {
    std::vector<ChunkRecord> r;
    r.reserve(chunks.size());
    for (const AirwayChunk& c : chunks) r.push_back(record(c));
    array(r);
  }
};

// A view of `n` values of T in the body (8-byte aligned, bounded).
template <class T>
struct Span {
  const T* data = nullptr;
  std::size_t size = 0;
  const T& operator[](std::size_t i) const { return data[i]; }
  const T* begin() const { return data; }
  const T* end() const { return data + size; }
  std::vector<T> copy() const {
    return size ? std::vector<T>(data, data + size) : std::vector<T>{};
  }
};

struct In : ByteReader {
  template <class T>
  Span<T> array() {
    align();
    const std::size_t n = count<T>();
    Span<T> v{reinterpret_cast<const T*>(s.data() + pos), n};
    if (reinterpret_cast<std::uintptr_t>(v.data) % alignof(T) != 0) badBytes("misaligned array");
    pos += n * sizeof(T);
    align();
    return v;
  }
  // Lists of values each in [0, bound).
  std::vector<std::vector<int>> lists(std::size_t count, int bound, const char* what) {
    const Span<std::uint32_t> first = array<std::uint32_t>();
    const Span<std::int32_t> all = array<std::int32_t>();
    if (first.size != count + 1 || first[0] != 0 || first[count] != all.size)
      badBytes(std::string(what) + ": list sizes");
    std::vector<std::vector<int>> v(count);
    for (std::size_t i = 0; i < count; ++i) {
      if (first[i + 1] < first[i] || first[i + 1] > all.size)
        badBytes(std::string(what) + ": list sizes");
      for (std::uint32_t j = first[i]; j < first[i + 1]; ++j) {
        if (all[j] < 0 || all[j] >= bound) badBytes(std::string(what) + ": out of range");
        v[i].push_back(all[j]);
      }
    }
    return v;
  }
};

bool finite(const float* v, int n) {
  for (int i = 0; i < n; ++i)
    if (!std::isfinite(v[i])) return false;
  return true;
}

// Chunks whose ranges lie within `indexCount` indices (whole triangles), of cells in [0, cells).
std::vector<AirwayChunk> readChunks(In& in, std::size_t indexCount, int cells, const char* what) {
  const Span<ChunkRecord> r = in.array<ChunkRecord>();
  std::vector<AirwayChunk> chunks(r.size);
  for (std::size_t k = 0; k < r.size; ++k) {
    const ChunkRecord& c = r[k];
    if (c.cell < 0 || c.cell >= cells) badBytes(std::string(what) + ": chunk cell out of range");
    if (c.firstIndex % 3 != 0 || c.indexCount % 3 != 0 ||
        std::uint64_t(c.firstIndex) + c.indexCount > indexCount)
      badBytes(std::string(what) + ": chunk range out of range");
    if (!finite(c.lo, 3) || !finite(c.hi, 3)) badBytes(std::string(what) + ": chunk bounds");
    chunks[k].cell = c.cell;
    chunks[k].firstIndex = c.firstIndex;
    chunks[k].indexCount = c.indexCount;
    chunks[k].bounds = Eigen::AlignedBox3f(Eigen::Vector3f(c.lo[0], c.lo[1], c.lo[2]),
                                           Eigen::Vector3f(c.hi[0], c.hi[1], c.hi[2]));
  }
  return chunks;
}

// Indices each below `vertices`, a whole number of triangles.
std::vector<std::uint32_t> readIndices(In& in, std::size_t vertices, const char* what) {
  const Span<std::uint32_t> r = in.array<std::uint32_t>();
  if (r.size % 3 != 0) badBytes(std::string(what) + ": not whole triangles");
  std::uint32_t most = 0;
  for (const std::uint32_t i : r) most = std::max(most, i);
  if (r.size > 0 && most >= vertices) badBytes(std::string(what) + ": vertex index out of range");
  return r.copy();
}

// Interleaved vertices, in place if `keeper` holds the bytes alive, else copied.
VertexFloats readVertices(In& in, bool inPlace) {
  const Span<float> r = in.array<float>();
  if (r.size % kVertexFloats != 0) badBytes("vertex array: not whole vertices");
  VertexFloats v;
  if (inPlace) {
    v.data = r.data;
    v.vertices = r.size / kVertexFloats;
  } else {
    v.own(r.copy());
  }
  return v;
}

// The Airway as it is now, where the setup depends on it: a loaded Airway changed
// afterwards keeps its key, not this.
std::uint64_t fingerprint(const Airway& a) {
  Out f;
  const auto hash = [&f](const auto& v) {  // the mesh's arrays: hashed where they are
    f.pod(std::uint64_t(v.size()));
    f.pod(
        xxh64(std::string_view(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(v[0]))));
  };
  hash(a.surface.vertices);
  hash(a.surface.normals);
  hash(a.surface.triangles);
  for (const Branch& b : a.centerline.branches) {
    f.pod(std::int32_t(b.parent));
    f.array(b.points.data(), b.points.size());
    f.array(b.radii);
  }
  const SdfGrid& g = a.sdf;
  for (int i = 0; i < 3; ++i) f.pod(g.origin[i]), f.pod(std::int32_t(g.dims[i]));
  f.pod(g.spacing);
  f.pod(g.band);
  f.pod(std::uint8_t(g.empty()));
  return xxh64(f.s);
}

void writeCells(Out& out, const AirwayCells& c) {
  out.array(c.indices);
  out.chunks(c.chunks);
  out.array(c.cellFirstChunk);
  std::vector<PortalRecord> portals;
  for (const Portal& p : c.portals) portals.push_back(record(p));
  out.array(portals);
  out.lists(c.cellPortals);
}

AirwayCells readCells(In& in, std::size_t vertices, std::size_t triangles, int cells) {
  AirwayCells c;
  c.indices = readIndices(in, vertices, "cells");
  if (c.indices.size() != 3 * triangles) badBytes("cells: not the mesh's triangles");
  c.chunks = readChunks(in, c.indices.size(), cells, "cells");
  c.cellFirstChunk = in.array<std::int32_t>().copy();
  const std::vector<int>& first = c.cellFirstChunk;
  if (int(first.size()) != cells + 1 || first[0] != 0 || first[cells] != int(c.chunks.size()))
    badBytes("cells: first chunks");
  for (int b = 0; b < cells; ++b) {
    if (first[b + 1] < first[b] || first[b + 1] > int(c.chunks.size()))
      badBytes("cells: first chunks");
    for (int k = first[b]; k < first[b + 1]; ++k)
      if (c.chunks[k].cell != b) badBytes("cells: a chunk in another cell's range");
  }
  const Span<PortalRecord> portals = in.array<PortalRecord>();
  for (const PortalRecord& r : portals) {
    if (r.parent < 0 || r.parent >= cells || r.child < 0 || r.child >= cells)
      badBytes("portal cell out of range");
    Portal p;
    p.parent = r.parent, p.child = r.child, p.radius = r.radius;
    p.center = Eigen::Vector3d(r.center[0], r.center[1], r.center[2]);
    p.normal = Eigen::Vector3d(r.normal[0], r.normal[1], r.normal[2]);
    p.junction = Eigen::AlignedBox3f(Eigen::Vector3f(r.lo[0], r.lo[1], r.lo[2]),
                                     Eigen::Vector3f(r.hi[0], r.hi[1], r.hi[2]));
    if (!p.center.allFinite() || !p.normal.allFinite() || !std::isfinite(p.radius) ||
        !finite(r.lo, 3) || !finite(r.hi, 3))
      badBytes("portal not finite");
    c.portals.push_back(p);
  }
  c.cellPortals = in.lists(std::size_t(cells), int(c.portals.size()), "cell portals");
  return c;
}

std::string hexBits(double v) {
  std::uint64_t bits;
  std::memcpy(&bits, &v, 8);
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(bits));
  return buf;
}

}  // namespace

RenderCacheEvent lastRenderCacheEvent() {
  return lastEvent;
}

std::string renderCacheKey(const Airway& airway, double contourStep) {
  if (airway.cacheKey.empty()) return {};
  return airway.cacheKey + "\nrender setup: format " + std::to_string(kRenderCacheFormat) +
         ", contour step " + hexBits(contourStep);
}

std::string encodeRenderSetup(const Airway& airway, const std::string& key,
                              const AirwayCells& cells,
                              const std::vector<Eigen::Vector3f>& contours,
                              const RenderAirway::Levels& levels) {
  // One buffer, sized up front (the arrays are most of it): the header with its sizes and
  // checksums patched in once the body is written.
  Out file;
  file.s.reserve(key.size() + 1024 +
                 4 * (cells.indices.size() + levels.coarseCells.indices.size() +
                      3 * contours.size() +
                      kVertexFloats * (levels.fine.vertices + levels.coarse.vertices)) +
                 (sizeof(ChunkRecord) + 16) * 2 * cells.chunks.size() +
                 sizeof(PortalRecord) * cells.portals.size() + 64 * cells.cellPortals.size() +
                 64 * levels.touching.size());
  file.s.append(kMagic, 8);
  file.pod(kRenderCacheFormat);
  file.pod(std::uint64_t(key.size()));
  file.s.append(key);
  file.pod(fingerprint(airway));
  const std::size_t sizeAt = file.s.size();
  file.pod(std::uint64_t(0));  // the body's size
  file.pod(std::uint64_t(0));  // the header's checksum
  file.pod(std::uint64_t(0));  // the body's
  file.align();
  const std::size_t bodyAt = file.s.size();  // 8-aligned: the body's alignment is the file's
  Out& body = file;
  writeCells(body, cells);
  body.array(contours.data(), contours.size());
  body.array(levels.fine.data, levels.fine.vertices * kVertexFloats);
  body.pod(std::uint32_t(levels.lod));
  body.pod(levels.lodSpacingMm);
  if (levels.lod) {
    body.array(levels.coarseCells.indices);
    body.chunks(levels.coarseCells.chunks);
    body.lists(levels.touching);
    body.array(levels.coarse.data, levels.coarse.vertices * kVertexFloats);
  }
  body.align();
  const auto patch = [&file](std::size_t at, std::uint64_t v) { std::memcpy(&file.s[at], &v, 8); };
  patch(sizeAt, file.s.size() - bodyAt);
  patch(sizeAt + 8, xxh64(std::string_view(file.s).substr(0, sizeAt + 8)));
  patch(sizeAt + 16, xxh64(std::string_view(file.s).substr(bodyAt)));
  return std::move(file.s);
}

std::unique_ptr<RenderSetup> decodeRenderSetup(std::string_view bytes, const Airway& airway,
                                               const std::string& key,
                                               std::shared_ptr<const void> keeper) {
  In head{{bytes}};
  if (bytes.size() < 8 || std::memcmp(bytes.data(), kMagic, 8) != 0) badBytes("not a render file");
  head.pos = 8;
  if (head.pod<std::uint32_t>() != kRenderCacheFormat) badBytes("another format");
  const auto keySize = head.pod<std::uint64_t>();
  if (keySize > kMaxKeyBytes) badBytes("key too long");
  head.need(keySize);
  if (bytes.substr(head.pos, keySize) != key) badBytes("another key (a foreign file)");
  head.pos += keySize;
  const auto print = head.pod<std::uint64_t>();
  const auto bodySize = head.pod<std::uint64_t>();
  const std::size_t headerEnd = head.pos;
  if (head.pod<std::uint64_t>() != xxh64(bytes.substr(0, headerEnd))) badBytes("header checksum");
  const auto sum = head.pod<std::uint64_t>();
  head.align();
  if (bytes.size() - head.pos != bodySize) badBytes("file length does not match");
  const std::string_view bodyBytes = bytes.substr(head.pos);
  if (xxh64(bodyBytes) != sum) badBytes("checksum mismatch");
  if (print != fingerprint(airway)) badBytes("another airway (the fingerprint)");

  const TriangleMesh& mesh = airway.surface;
  const int cells = int(airway.centerline.branches.size());
  In in{{bodyBytes}};
  auto setup = std::make_unique<RenderSetup>();
  setup->cells = readCells(in, mesh.vertices.size(), mesh.triangles.size(), cells);
  const Span<Eigen::Vector3f> contours = in.array<Eigen::Vector3f>();
  if (contours.size % 2 != 0) badBytes("contours: not whole lines");
  setup->contours = contours.copy();
  auto levels = std::make_unique<RenderAirway::Levels>();
  const bool inPlace = keeper != nullptr;
  levels->fine = readVertices(in, inPlace);
  if (levels->fine.vertices != mesh.vertices.size())
    badBytes("vertex array: not the mesh's vertices");
  const auto lod = in.pod<std::uint32_t>();
  levels->lodSpacingMm = in.pod<float>();
  if (lod > 1) badBytes("bad level flag");
  levels->lod = lod == 1;
  if (levels->lod) {
    if (!(levels->lodSpacingMm > 0) || !std::isfinite(levels->lodSpacingMm))
      badBytes("coarse spacing not > 0");
    // The indices first, checked against the vertex count that follows.
    const std::size_t at = in.pos;
    in.array<std::uint32_t>();
    in.array<ChunkRecord>();
    const std::size_t n = setup->cells.chunks.size();
    in.lists(n, int(n), "touching");
    const std::size_t coarseVertices = in.array<float>().size / kVertexFloats;
    in.pos = at;
    AirwayCells& c = levels->coarseCells;
    c.indices = readIndices(in, coarseVertices, "coarse cells");
    c.chunks = readChunks(in, c.indices.size(), cells, "coarse cells");
    if (c.chunks.size() != n) badBytes("coarse cells: not the fine chunks");
    for (std::size_t k = 0; k < n; ++k)
      if (c.chunks[k].cell != setup->cells.chunks[k].cell) badBytes("coarse cells: another cell");
    c.cellFirstChunk = setup->cells.cellFirstChunk;
    levels->touching = in.lists(n, int(n), "touching");
    levels->coarse = readVertices(in, inPlace);
  } else if (levels->lodSpacingMm != 0) {
    badBytes("coarse spacing without a coarse level");
  }
  in.align();
  if (in.pos != in.s.size()) badBytes("trailing bytes");
  levels->keeper = std::move(keeper);
  setup->levels = std::move(levels);
  return setup;
}

std::unique_ptr<RenderSetup> loadRenderSetup(const Airway& airway, double contourStep) {
  lastEvent = {};
  const AnatomyCacheSettings s = anatomyCache();
  const std::string key = renderCacheKey(airway, contourStep);
  if (!s.enabled || s.dir.empty() || key.empty()) return nullptr;
  RenderCacheEvent event;
  event.file = cacheFileOf(s.dir, key, ".render");
  event.outcome = RenderCacheEvent::Missing;
  if (auto mapped = std::make_shared<const MappedCacheFile>(event.file); mapped->ok()) {
    try {
      const std::string_view bytes = mapped->bytes();
      auto setup = decodeRenderSetup(bytes, airway, key, std::move(mapped));
      touchCacheFile(event.file);
      event.outcome = RenderCacheEvent::Hit;
      lastEvent = event;
      return setup;
    } catch (const std::runtime_error& e) {
      event.outcome = RenderCacheEvent::Rejected;
      event.reason = e.what();
    }
  } else {
    std::error_code ec;
    if (std::filesystem::exists(event.file, ec)) {
      event.outcome = RenderCacheEvent::Rejected;
      event.reason = "cannot be read (or empty)";
    }
  }
  lastEvent = event;
  return nullptr;
}

bool storeRenderSetup(const Airway& airway, double contourStep, const AirwayCells& cells,
                      const std::vector<Eigen::Vector3f>& contours,
                      const RenderAirway::Levels& levels) {
  const AnatomyCacheSettings s = anatomyCache();
  const std::string key = renderCacheKey(airway, contourStep);
  if (!s.enabled || s.dir.empty() || key.empty()) return false;
  bool stored = false;
  try {
    const std::string bytes = encodeRenderSetup(airway, key, cells, contours, levels);
    stored = storeCacheFile(
        s, cacheFileOf(s.dir, key, ".render"), bytes.size(),
        [&](std::ostream& o) { o.write(bytes.data(), std::streamsize(bytes.size())); });
  } catch (const std::exception&) {
    // A cache that cannot be written costs the next run a build, not this run.
  }
  lastEvent.stored = stored;
  return stored;
}

}  // namespace endoguide
