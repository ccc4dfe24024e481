#pragma once
// The render setup kept with the anatomy (issue 17): what RenderAirway makes
// of an Airway before it can draw it (the cells, portals and slice contours;
// both levels' interleaved vertex arrays with the SDF's normals and the ring
// coordinates; the coarse level's cells and the chunks touching each other)
// costs the real tree ~0.75 s and the demo's lung phantom ~0.43 s, the same
// every run. It is stored in the anatomy cache's folder after its first
// build, beside the Airway's file, and read back mapped on the next run: the
// GPU buffers are filled straight from the mapping.
//
// Key: the Airway's whole anatomy cache key (Airway::cacheKey, set by
// cachedAirway: the source's bytes, every parameter, the program's build),
// this format and the contour step. Only Airways that came through the cache
// have one; with the cache off (--no-cache) nothing is read or written.
//
// File (<16 hex digits>.render): a header (magic "EGRENDER", format, the whole
// key, a fingerprint of the Airway as it is now (its mesh, centerline and SDF
// lattice: an Airway changed after it was loaded keeps its key, not its
// fingerprint), the body's size) with its XXH64, the body's XXH64, then the
// body: each array as a count and its values, 8-byte aligned. A file that is
// short, long, foreign, another format, whose checksums, fingerprint or any
// index or range do not hold (every index below its vertex count, every
// chunk's range within its indices, every cell, portal and chunk number in
// range) is never used: the setup is built and the file replaced.
// Written atomically, bounded with the .airway files (model/scenario/anatomy_cache.h).
#include <Eigen/Core>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "model/anatomy/airway.h"
#include "model/scenario/anatomy_cache.h"
#include "render/airway_cells.h"
#include "render/scene.h"

namespace endoguide {

inline constexpr std::uint32_t kRenderCacheFormat = 2;
inline constexpr int kVertexFloats = 10;  // a vertex: position, normal, ring coordinates

// An interleaved vertex array (kVertexFloats a vertex): owned, or in a mapping.
struct VertexFloats {
  std::vector<float> owned;
  const float* data = nullptr;
  std::size_t vertices = 0;
  VertexFloats() = default;
  VertexFloats(const VertexFloats& o) { *this = o; }
  VertexFloats& operator=(const VertexFloats& o) {
    owned = o.owned;
    data = o.data == o.owned.data() ? owned.data() : o.data;
    vertices = o.vertices;
    return *this;
  }
  VertexFloats(VertexFloats&&) = default;  // the vector keeps its buffer
  VertexFloats& operator=(VertexFloats&&) = default;
  void own(std::vector<float> v) {
    owned = std::move(v);
    data = owned.data();
    vertices = owned.size() / kVertexFloats;
  }
};

struct RenderAirway::Levels {
  VertexFloats fine;  // the Airway's surface, in its vertex order (cells().indices index it)
  bool lod = false;   // a coarse level (render/airway_lod.h)
  float lodSpacingMm = 0;
  AirwayCells coarseCells;                 // its chunks line up with cells()'s
  std::vector<std::vector<int>> touching;  // fine chunks whose bounds overlap
  VertexFloats coarse;
  std::shared_ptr<const void> keeper;  // holds the arrays read in place alive (a mapping)
};

// A RenderAirway's setup as stored: the cells (their graph not set), the contours, the levels.
struct RenderSetup {
  AirwayCells cells;
  std::vector<Eigen::Vector3f> contours;
  std::unique_ptr<RenderAirway::Levels> levels;
};

// What the last load or store of this thread did (tests, benchmarks).
struct RenderCacheEvent {
  enum Outcome { Off, Hit, Missing, Rejected } outcome = Off;  // Rejected: a file, not trusted
  std::string reason;                                          // why not ("" otherwise)
  std::filesystem::path file;
  bool stored = false;  // a file was written
};
RenderCacheEvent lastRenderCacheEvent();

// The render cache's whole key of `airway` (empty if it has no anatomy cache key).
std::string renderCacheKey(const Airway& airway, double contourStep);

// The setup of `airway` from the cache, or null (the cache off, no key, no file, a file not
// trusted: lastRenderCacheEvent says which).
std::unique_ptr<RenderSetup> loadRenderSetup(const Airway& airway, double contourStep);
// Stores it (if the cache is on and the airway has a key); false if not written.
bool storeRenderSetup(const Airway& airway, double contourStep, const AirwayCells& cells,
                      const std::vector<Eigen::Vector3f>& contours,
                      const RenderAirway::Levels& levels);

// The file's bytes, and back: decode throws std::runtime_error naming what does not hold for
// `airway` under `key`. `keeper` (may be null) holds `bytes` alive: the vertex arrays then
// point into them, else they are copied.
std::string encodeRenderSetup(const Airway& airway, const std::string& key,
                              const AirwayCells& cells,
                              const std::vector<Eigen::Vector3f>& contours,
                              const RenderAirway::Levels& levels);
std::unique_ptr<RenderSetup> decodeRenderSetup(std::string_view bytes, const Airway& airway,
                                               const std::string& key,
                                               std::shared_ptr<const void> keeper);

}  // namespace endoguide
