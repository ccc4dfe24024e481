#include "model/geometry/sdf_grid.h"

#include <algorithm>
#include <cstdint>
#include <cstring>

namespace endoguide {

Eigen::Vector3d SdfGrid::gradient(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d g = (p - origin) / spacing;
  const int i = int(std::floor(g.x())), j = int(std::floor(g.y())), k = int(std::floor(g.z()));
  if (i < 0 || j < 0 || k < 0 || i + 1 >= dims.x() || j + 1 >= dims.y() || k + 1 >= dims.z())
    return Eigen::Vector3d::Zero();
  const double fx = g.x() - i, fy = g.y() - j, fz = g.z() - k;
  auto v = [&](int a, int b, int c) { return double(at(i + a, j + b, k + c)); };
  // Partial derivatives of the trilinear interpolant, per voxel edge.
  const double dx = (1 - fy) * (1 - fz) * (v(1, 0, 0) - v(0, 0, 0)) +
                    fy * (1 - fz) * (v(1, 1, 0) - v(0, 1, 0)) +
                    (1 - fy) * fz * (v(1, 0, 1) - v(0, 0, 1)) + fy * fz * (v(1, 1, 1) - v(0, 1, 1));
  const double dy = (1 - fx) * (1 - fz) * (v(0, 1, 0) - v(0, 0, 0)) +
                    fx * (1 - fz) * (v(1, 1, 0) - v(1, 0, 0)) +
                    (1 - fx) * fz * (v(0, 1, 1) - v(0, 0, 1)) + fx * fz * (v(1, 1, 1) - v(1, 0, 1));
  const double dz = (1 - fx) * (1 - fy) * (v(0, 0, 1) - v(0, 0, 0)) +
                    fx * (1 - fy) * (v(1, 0, 1) - v(1, 0, 0)) +
                    (1 - fx) * fy * (v(0, 1, 1) - v(0, 1, 0)) + fx * fy * (v(1, 1, 1) - v(1, 1, 0));
  return Eigen::Vector3d(dx, dy, dz) / spacing;
}

bool SdfGrid::sameBits(float a, float b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

const float* SdfGrid::own(std::size_t b) {
  const float* p = brickData(b);
  if (owned(p)) return p;
  float* mine = new float[kBrickVoxels];
  std::copy_n(p, kBrickVoxels, mine);
  const float* expected = p;
  if (__atomic_compare_exchange_n(&bricks_[b], &expected, static_cast<const float*>(mine), false,
                                  __ATOMIC_ACQ_REL, __ATOMIC_ACQUIRE))
    return mine;
  delete[] mine;  // another thread gave it values first
  return expected;
}

void SdfGrid::setTile(std::size_t b, bool minus) {
  const float* p = bricks_[b];
  if (owned(p)) delete[] p;
  bricks_[b] = tiles_.get() + (minus ? kBrickVoxels : 0);
}

void SdfGrid::shareValues(std::shared_ptr<const void> keeper, const float* begin,
                          const float* end) {
  CHECK(!bricks_.empty() && keeper && begin <= end);
  CHECK(sharedBytes_ == 0 || keeper == sharedKeeper_);  // one range a grid
  sharedKeeper_ = std::move(keeper);
  sharedBegin_ = std::uintptr_t(begin);
  sharedBytes_ = std::uintptr_t(end) - std::uintptr_t(begin);
}

void SdfGrid::setShared(std::size_t b, const float* values) {
  CHECK(b < bricks_.size() && isShared(values) && isShared(values + kBrickVoxels - 1) &&
        std::uintptr_t(values) % alignof(float) == 0);
  const float* p = bricks_[b];
  if (owned(p)) delete[] p;
  bricks_[b] = values;
}

std::size_t SdfGrid::valueBricks() const {
  std::size_t n = 0;
  for (const float* p : bricks_) n += !isTile(p);
  return n;
}

std::size_t SdfGrid::sharedBricks() const {
  std::size_t n = 0;
  for (const float* p : bricks_) n += isShared(p);
  return n;
}

std::size_t SdfGrid::memoryBytes() const {
  return valueBricks() * kBrickVoxels * sizeof(float) + bricks_.size() * sizeof(float*) +
         (tiles_ ? 2 * kBrickVoxels * sizeof(float) : 0);
}

void SdfGrid::prune(int layer0, int layer1) {
  if (bricks_.empty()) return;
  const Eigen::Vector3i n = brickDims();
  if (layer1 < 0) layer1 = n.z();
  const float minus = -band;
  const std::size_t perLayer = std::size_t(n.x()) * std::size_t(n.y());
  for (std::size_t b = perLayer * std::size_t(layer0); b < perLayer * std::size_t(layer1); ++b) {
    const float* p = bricks_[b];
    if (isTile(p)) continue;
    const auto all = [&](float v) {
      return std::all_of(p, p + kBrickVoxels, [&](float x) { return sameBits(x, v); });
    };
    if (all(band))
      setTile(b, false);
    else if (all(minus))
      setTile(b, true);
  }
}

void SdfGrid::release() {
  for (const float* p : bricks_)
    if (owned(p)) delete[] p;
  bricks_.clear();
  tiles_.reset();
  sharedKeeper_.reset();
  sharedBegin_ = sharedBytes_ = 0;
}

SdfGrid::~SdfGrid() {
  release();
}

SdfGrid::SdfGrid(const SdfGrid& other)
    : origin(other.origin),
      spacing(other.spacing),
      dims(other.dims),
      band(other.band),
      sharedKeeper_(other.sharedKeeper_),
      sharedBegin_(other.sharedBegin_),
      sharedBytes_(other.sharedBytes_) {
  if (other.bricks_.empty()) return;
  tiles_.reset(new float[2 * kBrickVoxels]);
  std::copy_n(other.tiles_.get(), 2 * kBrickVoxels, tiles_.get());
  bricks_.assign(other.bricks_.size(), tiles_.get());
  for (std::size_t b = 0; b < bricks_.size(); ++b) {
    const float* p = other.bricks_[b];
    if (p == other.tiles_.get() + kBrickVoxels) {
      bricks_[b] = tiles_.get() + kBrickVoxels;
    } else if (other.isShared(p)) {
      bricks_[b] = p;  // read-only: the copy shares them too
    } else if (!other.isTile(p)) {
      float* mine = new float[kBrickVoxels];
      std::copy_n(p, kBrickVoxels, mine);
      bricks_[b] = mine;
    }
  }
}

SdfGrid::SdfGrid(SdfGrid&& other) noexcept
    : origin(other.origin),
      spacing(other.spacing),
      dims(other.dims),
      band(other.band),
      bricks_(std::move(other.bricks_)),
      tiles_(std::move(other.tiles_)),
      sharedKeeper_(std::move(other.sharedKeeper_)),
      sharedBegin_(other.sharedBegin_),
      sharedBytes_(other.sharedBytes_) {
  other.bricks_.clear();
  other.sharedBegin_ = other.sharedBytes_ = 0;
}

SdfGrid& SdfGrid::operator=(const SdfGrid& other) {
  if (this != &other) *this = SdfGrid(other);
  return *this;
}

SdfGrid& SdfGrid::operator=(SdfGrid&& other) noexcept {
  if (this == &other) return *this;
  release();
  origin = other.origin, spacing = other.spacing, dims = other.dims, band = other.band;
  bricks_ = std::move(other.bricks_);
  tiles_ = std::move(other.tiles_);
  sharedKeeper_ = std::move(other.sharedKeeper_);
  sharedBegin_ = other.sharedBegin_, sharedBytes_ = other.sharedBytes_;
  other.bricks_.clear();
  other.sharedBegin_ = other.sharedBytes_ = 0;
  return *this;
}

void SdfGrid::reset() {
  release();
  CHECK((dims.array() >= 0).all());
  if (voxels() == 0) return;
  tiles_.reset(new float[2 * kBrickVoxels]);
  std::fill_n(tiles_.get(), kBrickVoxels, band);
  std::fill_n(tiles_.get() + kBrickVoxels, kBrickVoxels, -band);
  bricks_.assign(std::size_t(brickDims().cast<std::int64_t>().prod()), tiles_.get());
}

void SdfGrid::readBox(const Eigen::Vector3i& lo, const Eigen::Vector3i& size, float* out) const {
  CHECK((lo.array() >= 0).all() && (size.array() >= 0).all() && (lo + size).x() <= dims.x() &&
        (lo + size).y() <= dims.y() && (lo + size).z() <= dims.z());
  for (int z = 0; z < size.z(); ++z)
    for (int y = 0; y < size.y(); ++y) {
      const int k = lo.z() + z, j = lo.y() + y;
      float* row = out + std::int64_t(size.x()) * (y + std::int64_t(size.y()) * z);
      for (int x = 0; x < size.x();) {
        const int i = lo.x() + x;
        const int run = std::min(kBrick - (i & kBrickMask), size.x() - x);
        std::copy_n(brickData(brickOf(i, j, k)) + local(i, j, k), run, row + x);
        x += run;
      }
    }
}

bool sameValues(const SdfGrid& a, const SdfGrid& b) {
  if (a.dims != b.dims || a.origin != b.origin || a.spacing != b.spacing ||
      std::memcmp(&a.band, &b.band, sizeof a.band) != 0)
    return false;
  const Eigen::Vector3i n = a.brickDims();
  for (int bk = 0; bk < n.z(); ++bk)
    for (int bj = 0; bj < n.y(); ++bj)
      for (int bi = 0; bi < n.x(); ++bi) {
        const std::size_t number = a.brickNumber(bi, bj, bk);
        const SdfGrid::Brick ka = a.brickKind(number), kb = b.brickKind(number);
        if (ka == kb && ka != SdfGrid::Brick::kValues) continue;
        const float *pa = a.brickValues(number), *pb = b.brickValues(number);
        // Only the voxels inside the grid (padding is never read).
        for (int z = 0; z < SdfGrid::kBrick && bk * SdfGrid::kBrick + z < a.dims.z(); ++z)
          for (int y = 0; y < SdfGrid::kBrick && bj * SdfGrid::kBrick + y < a.dims.y(); ++y) {
            const int row = (z * SdfGrid::kBrick + y) * SdfGrid::kBrick;
            const int len = std::min(SdfGrid::kBrick, a.dims.x() - bi * SdfGrid::kBrick);
            if (std::memcmp(pa + row, pb + row, std::size_t(len) * sizeof(float)) != 0)
              return false;
          }
      }
  return true;
}

std::vector<float> denseValues(const SdfGrid& grid) {
  std::vector<float> out(std::size_t(grid.voxels()));
  std::size_t n = 0;
  for (int k = 0; k < grid.dims.z(); ++k)
    for (int j = 0; j < grid.dims.y(); ++j)
      for (int i = 0; i < grid.dims.x(); ++i) out[n++] = grid.at(i, j, k);
  return out;
}

namespace {

// Voxels to add below and above so that `grid`'s lattice covers [lo, hi].
void coverage(const SdfGrid& grid, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
              Eigen::Vector3i& addLo, Eigen::Vector3i& addHi) {
  const double h = grid.spacing;
  addLo = ((grid.origin - lo) / h).array().ceil().cast<int>().max(0);
  addHi = ((hi - grid.maxCorner()) / h).array().ceil().cast<int>().max(0);
}

// The lattice of makeGrid: origin, spacing, dims; no values.
SdfGrid lattice(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double spacing, float band) {
  SdfGrid grid;
  const double margin = band + 2 * spacing;
  grid.spacing = spacing;
  grid.band = band;
  grid.origin = lo.array() - margin;
  const Eigen::Vector3d extent = (hi - lo).array() + 2 * margin;
  grid.dims = (extent / spacing).array().ceil().cast<int>() + 1;
  return grid;
}

}  // namespace

SdfGrid makeGrid(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double spacing, float band) {
  SdfGrid grid = lattice(lo, hi, spacing, band);
  grid.reset();
  return grid;
}

SdfGrid makeGridAt(const Eigen::Vector3d& origin, double spacing, const Eigen::Vector3i& dims,
                   float band) {
  CHECK(spacing > 0 && (dims.array() >= 0).all());
  SdfGrid grid;
  grid.origin = origin;
  grid.spacing = spacing;
  grid.dims = dims;
  grid.band = band;
  grid.reset();
  return grid;
}

SdfGrid makeGrid(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double spacing, float band,
                 const Eigen::AlignedBox3d& also) {
  SdfGrid grid = lattice(lo, hi, spacing, band);
  if (!also.isEmpty()) {
    Eigen::Vector3i addLo, addHi;
    coverage(grid, also.min(), also.max(), addLo, addHi);
    grid.origin -= spacing * addLo.cast<double>();
    grid.dims += addLo + addHi;
  }
  grid.reset();
  return grid;
}

void growGrid(SdfGrid& grid, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  Eigen::Vector3i addLo, addHi;
  coverage(grid, lo, hi, addLo, addHi);
  if (addLo.isZero() && addHi.isZero()) return;
  SdfGrid grown = makeGridAt(grid.origin - grid.spacing * addLo.cast<double>(), grid.spacing,
                             grid.dims + addLo + addHi, grid.band);
  // Only the bricks that are not +band tiles hold anything to copy.
  const Eigen::Vector3i n = grid.brickDims();
  for (int bk = 0; bk < n.z(); ++bk)
    for (int bj = 0; bj < n.y(); ++bj)
      for (int bi = 0; bi < n.x(); ++bi) {
        if (grid.brickKind(grid.brickNumber(bi, bj, bk)) == SdfGrid::Brick::kPlus) continue;
        const Eigen::Vector3i v0 = SdfGrid::kBrick * Eigen::Vector3i(bi, bj, bk);
        const Eigen::Vector3i v1 = (v0.array() + SdfGrid::kBrick).min(grid.dims.array());
        for (int k = v0.z(); k < v1.z(); ++k)
          for (int j = v0.y(); j < v1.y(); ++j)
            for (int i = v0.x(); i < v1.x(); ++i)
              grown.set(i + addLo.x(), j + addLo.y(), k + addLo.z(), grid.at(i, j, k));
      }
  grown.prune();
  grid = std::move(grown);
}

}  // namespace endoguide
