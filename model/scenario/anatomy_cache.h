#pragma once
// The anatomy cache (issue 17): an Airway is built once per source and kept
// in a file, loaded on the next run instead of being built again.
//
// Where: $XDG_CACHE_HOME/endoguide, else $HOME/.cache/endoguide, or a folder
// the user names (endoguide --cache DIR; --no-cache turns it off). Off in
// the library until someone turns it on (the app does): unit tests and
// benchmarks never touch a user's cache.
//
// Key: a text naming everything that changes the Airway: the caller's part
// (model/scenario/scenario.cc: the source's kind and path, the content hash
// of every file it reads, the anatomy section, scale, AirwayOptions) and
// this file's part (the cache format, the program version, the atlas tree's
// hash, and the running program's size and modification time, so a rebuilt
// program never reads what an older build wrote). A file is named by the
// key's hash and holds the whole key, compared byte for byte.
//
// File: a header (magic "EGAIRWAY", format, the whole key, the grid's
// voxel count, band and the build's memory estimate, section sizes) with its
// XXH64; then the payload (as it is, not compressed: every field of the
// Airway but the SDF's values, and the SDF's lattice with one kind byte per
// 8^3 brick: a +band tile, a -band tile or values), zeros up to a 4 KiB
// boundary (checked to be zeros); then the value
// bricks as they are (512 floats each; distances do not compress). The
// sections' checksum: XXH64 of the XXH64s of the payload and of each 4 MiB
// of bricks (two threads check it). A file that is short, long, foreign
// (another key, format or program), whose checksums or structure do not
// hold, is never trusted: the Airway is built and the file replaced.
// A hit's SDF reads its value bricks in place from a read-only mapping of
// the file (SdfGrid::shareValues; a write copies the brick), which it holds
// alive: a load costs the checksum, the payload and the brick table, not a
// copy of the values (the real tree at 0.5 mm: 158 MB of bricks).
// An entry whose grid is beyond the memory budget (--max-memory) is not
// loaded: the build runs and refuses it, as it would without the cache.
//
// Written atomically (a temp file in the folder, renamed into place): two
// processes building the same key both write complete files, the last
// rename wins, a reader sees one or the other. Bounded: after a write the
// folder's files beyond maxBytes go, least recently used first (a hit
// touches its file); default 2 GiB, ENDOGUIDE_CACHE_MAX or --cache-max.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <iosfwd>
#include <string>
#include <string_view>

#include "model/anatomy/airway.h"

namespace endoguide {

inline constexpr std::int64_t kDefaultAnatomyCacheBytes = std::int64_t(2) << 30;  // 2 GiB
// 2: the SDF as bricks; 3: read in place; 4: the payload not compressed
inline constexpr std::uint32_t kAnatomyCacheFormat = 4;

struct AnatomyCacheSettings {
  bool enabled = false;                               // the library default; the app turns it on
  std::filesystem::path dir;                          // the cache folder (made when first written)
  std::int64_t maxBytes = kDefaultAnatomyCacheBytes;  // the folder's bound, bytes
};

void setAnatomyCache(const AnatomyCacheSettings& settings);
AnatomyCacheSettings anatomyCache();
// $XDG_CACHE_HOME/endoguide if that is an absolute path, else $HOME/.cache/endoguide;
// empty if neither is set.
std::filesystem::path defaultAnatomyCacheDir();

// What the last cachedAirway call of this thread did (tests, benchmarks).
struct AnatomyCacheEvent {
  enum Outcome {
    Off,
    Hit,
    Built,
    Rebuilt
  } outcome = Off;             // Rebuilt: a file was there, not trusted
  std::string reason;          // why a file was not trusted ("" otherwise)
  std::filesystem::path file;  // the cache file of the key
  bool stored = false;         // a file was written
};
AnatomyCacheEvent lastAnatomyCacheEvent();

// The Airway of `key` from the cache, or build() stored under it. With the
// cache off: build(). A cache that cannot be read or written (no folder, no
// permission, a full disk) costs a build, never the run. On a hit
// Airway::buildMs is the load's wall time.
Airway cachedAirway(const std::string& key, const std::function<Airway()>& build);

// The cache file's path for `key` in `dir` (<16 hex digits>.airway).
std::filesystem::path anatomyCacheFile(const std::filesystem::path& dir, const std::string& key);
// The whole key cachedAirway stores: `key` and this program's part.
std::string fullAnatomyCacheKey(const std::string& key);

// The file's bytes for an Airway under a (full) key, and back. decode throws
// std::runtime_error naming what does not hold for a file that is not a
// complete, intact Airway file of exactly this key.
std::string encodeAirwayFile(const Airway& airway, const std::string& fullKey);
Airway decodeAirwayFile(std::string_view bytes, const std::string& fullKey);

// --- Files derived from an Airway, kept in the same folder (render/render_cache.h) ------
// The same guarantees as the Airway's files: written atomically, bounded together with
// them (the folder's .airway and .render files, least recently used first), mapped
// read-only (never written in place: replaced by rename, removed by unlink).

// `dir`/<the XXH64 of `key` in 16 hex digits><`extension`> (e.g. ".render").
std::filesystem::path cacheFileOf(const std::filesystem::path& dir, const std::string& key,
                                  const std::string& extension);

// A cache file mapped read-only (ok() false if it cannot be opened or mapped).
class MappedCacheFile {
 public:
  explicit MappedCacheFile(const std::filesystem::path& path);
  ~MappedCacheFile();
  MappedCacheFile(const MappedCacheFile&) = delete;
  MappedCacheFile& operator=(const MappedCacheFile&) = delete;
  bool ok() const;
  std::string_view bytes() const;

 private:
  void* data_;
  std::size_t size_ = 0;
};

// Writes `bytes` bytes by `write` to `file` (in settings.dir) through a temp file renamed into
// place, if they fit settings.maxBytes, then bounds the folder to it: false if not written.
bool storeCacheFile(const AnatomyCacheSettings& settings, const std::filesystem::path& file,
                    std::uint64_t bytes, const std::function<void(std::ostream&)>& write);
// Marks `file` recently used (a hit), for the bound.
void touchCacheFile(const std::filesystem::path& file);

// XXH64 (the reference algorithm; seed 0 of "" is ef46db3751d8e999).
std::uint64_t xxh64(std::string_view bytes, std::uint64_t seed = 0);
// Content hash of a file, or of a folder (every regular file below it, by
// relative path in sorted order, names included): 16 hex digits and the byte
// count, e.g. "0123456789abcdef:1024". InputError naming the path if unreadable.
std::string contentHash(const std::filesystem::path& path);

}  // namespace endoguide
