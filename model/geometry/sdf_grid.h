#pragma once
// The lumen as a signed distance field on a regular grid: mm, negative inside
// the lumen. Values beyond the narrow band around the wall are clamped to
// +-band; queries outside the grid return +band (outside the lumen).
//
// Storage: bricks of 8x8x8 voxels. A brick whose voxels are all +band or all
// -band (far outside, deep inside) is a constant tile and costs no memory; a
// brick is given its own 512 values when a voxel of it is first set to
// something else (set() may run on many threads at once, for distinct
// voxels). prune() turns bricks that became constant back into tiles. A
// brick may also read values held elsewhere (shareValues: a read-only file
// mapping, the anatomy cache), copied on its first write. Every read gives
// the bits a dense array would hold.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <memory>
#include <vector>

#include "model/base/check.h"

namespace endoguide {

struct SdfGrid {
  static constexpr int kBrickBits = 3, kBrick = 1 << kBrickBits, kBrickMask = kBrick - 1;
  static constexpr int kBrickVoxels = kBrick * kBrick * kBrick;

  // The lattice, fixed by makeGrid / makeGridAt: dims and band must not be
  // changed afterwards (the bricks are sized by dims, the tiles hold +-band).
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // world position of voxel (0,0,0), mm
  double spacing = 1.0;                              // voxel edge, mm
  Eigen::Vector3i dims = Eigen::Vector3i::Zero();    // voxels per axis
  float band = 0.0f;                                 // |values| <= band, mm

  SdfGrid() = default;
  SdfGrid(const SdfGrid& other);
  SdfGrid(SdfGrid&& other) noexcept;
  SdfGrid& operator=(const SdfGrid& other);
  SdfGrid& operator=(SdfGrid&& other) noexcept;
  ~SdfGrid();

  // A voxel's number, x fastest, then y, z (not a storage offset).
  std::int64_t index(int i, int j, int k) const {
    CHECK(i >= 0 && j >= 0 && k >= 0 && i < dims.x() && j < dims.y() && k < dims.z());
    return i + std::int64_t(dims.x()) * (j + std::int64_t(dims.y()) * k);
  }
  std::int64_t voxels() const { return dims.cast<std::int64_t>().prod(); }
  Eigen::Vector3d voxelCenter(int i, int j, int k) const {
    return origin + spacing * Eigen::Vector3d(i, j, k);
  }
  float at(int i, int j, int k) const {
    CHECK(i >= 0 && j >= 0 && k >= 0 && i < dims.x() && j < dims.y() && k < dims.z());
    return brickData(brickOf(i, j, k))[local(i, j, k)];
  }
  // Threads may set distinct voxels at once (also of one brick).
  void set(int i, int j, int k, float v) {
    CHECK(i >= 0 && j >= 0 && k >= 0 && i < dims.x() && j < dims.y() && k < dims.z());
    const std::size_t b = brickOf(i, j, k);
    const int l = local(i, j, k);
    const float* p = brickData(b);
    if (!owned(p)) {
      if (sameBits(p[l], v)) return;
      p = own(b);
    }
    const_cast<float*>(p)[l] = v;
  }
  bool empty() const { return bricks_.empty(); }

  // Trilinear value at a world point, mm.
  float value(const Eigen::Vector3d& p) const {
    const double inv = 1.0 / spacing;
    const double gx = (p.x() - origin.x()) * inv, gy = (p.y() - origin.y()) * inv,
                 gz = (p.z() - origin.z()) * inv;
    // The cell (i, j, k) = floor(g) must have its far corner in the grid:
    // 0 <= floor(g) <= dims - 2, i.e. 0 <= g < dims - 1 (false for NaN).
    // Then int(g) is floor(g).
    if (!(gx >= 0 && gy >= 0 && gz >= 0 && gx < dims.x() - 1 && gy < dims.y() - 1 &&
          gz < dims.z() - 1))
      return band;
    const int i = int(gx), j = int(gy), k = int(gz);
    const float fx = float(gx - i), fy = float(gy - j), fz = float(gz - k);
    const int li = i & kBrickMask, lj = j & kBrickMask, lk = k & kBrickMask;
    const std::size_t nx = std::size_t((dims.x() + kBrickMask) >> kBrickBits),
                      ny = std::size_t((dims.y() + kBrickMask) >> kBrickBits);
    const std::size_t b = std::size_t(i >> kBrickBits) +
                          nx * (std::size_t(j >> kBrickBits) + ny * std::size_t(k >> kBrickBits));
    constexpr int sy = kBrick, sz = kBrick * kBrick;
    float c[8];  // corner (a, b, c) at c[a + 2 b + 4 c]
    if (li != kBrickMask && lj != kBrickMask && lk != kBrickMask) {
      // The eight corners share a brick: one lookup.
      const float* q = brickData(b) + (li | lj << kBrickBits | lk << (2 * kBrickBits));
      c[0] = q[0], c[1] = q[1], c[2] = q[sy], c[3] = q[sy + 1];
      c[4] = q[sz], c[5] = q[sz + 1], c[6] = q[sz + sy], c[7] = q[sz + sy + 1];
    } else {
      // Per axis: the far corner in the same brick or (at its last voxel) in
      // the next one, at local 0.
      const std::size_t bx = li == kBrickMask, by = lj == kBrickMask ? nx : 0,
                        bz = lk == kBrickMask ? nx * ny : 0;
      const int x0 = li, x1 = (li + 1) & kBrickMask, y0 = lj * sy,
                y1 = ((lj + 1) & kBrickMask) * sy, z0 = lk * sz, z1 = ((lk + 1) & kBrickMask) * sz;
      c[0] = brickData(b)[x0 + y0 + z0];
      c[1] = brickData(b + bx)[x1 + y0 + z0];
      c[2] = brickData(b + by)[x0 + y1 + z0];
      c[3] = brickData(b + bx + by)[x1 + y1 + z0];
      c[4] = brickData(b + bz)[x0 + y0 + z1];
      c[5] = brickData(b + bx + bz)[x1 + y0 + z1];
      c[6] = brickData(b + by + bz)[x0 + y1 + z1];
      c[7] = brickData(b + bx + by + bz)[x1 + y1 + z1];
    }
    const float c00 = c[0] + fx * (c[1] - c[0]);
    const float c10 = c[2] + fx * (c[3] - c[2]);
    const float c01 = c[4] + fx * (c[5] - c[4]);
    const float c11 = c[6] + fx * (c[7] - c[6]);
    const float c0 = c00 + fy * (c10 - c00), c1 = c01 + fy * (c11 - c01);
    return c0 + fz * (c1 - c0);
  }

  // Gradient of the trilinear interpolant at a world point (1/1: mm per mm).
  Eigen::Vector3d gradient(const Eigen::Vector3d& p) const;

  bool contains(const Eigen::Vector3d& p) const {
    const Eigen::Vector3d g = (p - origin) / spacing;
    return g.minCoeff() >= 0 && g.x() < dims.x() - 1 && g.y() < dims.y() - 1 &&
           g.z() < dims.z() - 1;
  }
  Eigen::Vector3d maxCorner() const {
    return origin + spacing * (dims.cast<double>().array() - 1).matrix();
  }

  // Bricks: brick (bi, bj, bk) holds voxels [8 bi, 8 bi + 8) x ... (those
  // beyond dims are padding, never read); inside a brick x is fastest, then
  // y, z. A brick is a tile (+band or -band everywhere) or has its values.
  enum class Brick { kPlus, kMinus, kValues };
  Eigen::Vector3i brickDims() const { return (dims.array() + kBrickMask) / kBrick; }
  std::size_t bricks() const { return bricks_.size(); }
  std::size_t brickNumber(int bi, int bj, int bk) const {
    const Eigen::Vector3i n = brickDims();
    return std::size_t(bi + std::int64_t(n.x()) * (bj + std::int64_t(n.y()) * bk));
  }
  Brick brickKind(std::size_t b) const {
    const float* p = brickData(b);
    return p == tiles_.get()                  ? Brick::kPlus
           : p == tiles_.get() + kBrickVoxels ? Brick::kMinus
                                              : Brick::kValues;
  }
  // The brick's 512 values (a tile's shared ones too).
  const float* brickValues(std::size_t b) const { return brickData(b); }
  // The brick's own values, allocated (filled from its tile) if it had none.
  float* brickForWrite(std::size_t b) { return const_cast<float*>(own(b)); }
  // Makes the brick a tile, dropping its values.
  void setTile(std::size_t b, bool minus);
  // Shared values: brick b reads the 512 floats at `values` (4-byte aligned,
  // inside [begin, end) of the memory `keeper` holds alive) until its first
  // write gives it a copy of its own. One range a grid; its copies share it.
  void shareValues(std::shared_ptr<const void> keeper, const float* begin, const float* end);
  void setShared(std::size_t b, const float* values);
  std::size_t valueBricks() const;   // bricks with values (their own or shared)
  std::size_t sharedBricks() const;  // of those, the shared ones
  std::size_t memoryBytes() const;   // values (own and shared), tiles and brick table
  // Bricks whose values are all +band or all -band (bit for bit) become
  // tiles; those of the brick layers [layer0, layer1) along z (-1: all), so
  // tasks may prune disjoint layers at once.
  void prune(int layer0 = 0, int layer1 = -1);
  // Every voxel +band (every brick a tile), on the lattice as it is set.
  void reset();
  // The values of the voxel box [lo, lo + size) (inside the grid) into
  // out[size.prod()], x fastest, then y, z: brick row by brick row.
  void readBox(const Eigen::Vector3i& lo, const Eigen::Vector3i& size, float* out) const;

 private:
  std::size_t brickOf(int i, int j, int k) const {
    const Eigen::Vector3i n = brickDims();
    return std::size_t((i >> kBrickBits) +
                       std::int64_t(n.x()) *
                           ((j >> kBrickBits) + std::int64_t(n.y()) * (k >> kBrickBits)));
  }
  static int local(int i, int j, int k) {
    return (i & kBrickMask) | ((j & kBrickMask) << kBrickBits) |
           ((k & kBrickMask) << (2 * kBrickBits));
  }
  const float* brickData(std::size_t b) const {
    return __atomic_load_n(&bricks_[b], __ATOMIC_ACQUIRE);
  }
  bool isTile(const float* p) const {
    return p == tiles_.get() || p == tiles_.get() + kBrickVoxels;
  }
  bool isShared(const float* p) const {  // one compare (an empty range: never)
    return std::uintptr_t(p) - sharedBegin_ < sharedBytes_;
  }
  bool owned(const float* p) const { return !isTile(p) && !isShared(p); }  // new[]'ed here
  static bool sameBits(float a, float b);
  const float* own(std::size_t b);  // the brick's own values (allocated on first use)
  void release();

  std::vector<const float*> bricks_;          // per brick: its own values (new[]), a tile of tiles_
                                              // or shared values (sharedBegin_, sharedBytes_)
  std::unique_ptr<float[]> tiles_;            // 2 x 512: +band, -band
  std::shared_ptr<const void> sharedKeeper_;  // holds the shared values alive
  std::uintptr_t sharedBegin_ = 0;
  std::uintptr_t sharedBytes_ = 0;
};

// Every voxel of a and b holds the same bits, on the same lattice.
bool sameValues(const SdfGrid& a, const SdfGrid& b);
// Every value, x fastest, then y, z: a dense copy, for tests and small grids.
std::vector<float> denseValues(const SdfGrid& grid);

// An empty grid covering [lo, hi] (mm) plus a margin, every value = band.
SdfGrid makeGrid(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double spacing, float band);
// A grid on the given lattice (voxel (0,0,0) at `origin`, mm), every value = band.
SdfGrid makeGridAt(const Eigen::Vector3d& origin, double spacing, const Eigen::Vector3i& dims,
                   float band);
// The grid makeGrid(lo, hi, ...) then growGrid(also) would give (the same
// lattice, whole voxels added), allocated once: sized up front for what is
// written later (the proximal extension), so no grown copy is made. An empty
// `also` adds nothing.
SdfGrid makeGrid(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double spacing, float band,
                 const Eigen::AlignedBox3d& also);
// Grows `grid` on its own lattice by whole voxels until it covers [lo, hi]
// (mm): old values are kept (copied, not resampled), new ones are +band.
// Nothing is copied when the grid covers [lo, hi] already.
void growGrid(SdfGrid& grid, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi);

}  // namespace endoguide
