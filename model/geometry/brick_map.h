#pragma once
// A sparse voxel map over a dense grid's index space: 8x8x8 bricks allocated
// on first write, so per-voxel state of a thin region (the band around a
// wall, the lumen's voxels) costs memory only where it is used.
#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <vector>

#include "model/base/check.h"

namespace endoguide {

template <class T>
class BrickMap {
 public:
  static constexpr int kBits = 3, kSize = 1 << kBits, kMask = kSize - 1;

  BrickMap(const Eigen::Vector3i& dims, T empty)
      : empty_(empty),
        dims_(dims),
        bdims_((dims.array() + kMask) / kSize),
        bricks_(std::size_t(bdims_.cast<std::int64_t>().prod())) {}

  T get(int i, int j, int k) const {
    const auto& b = bricks_[brick(i, j, k)];
    return b ? b[local(i, j, k)] : empty_;
  }
  // Allocates the brick on first use. Threads may write concurrently to
  // disjoint z-ranges aligned to kSize.
  T& at(int i, int j, int k) {
    auto& b = bricks_[brick(i, j, k)];
    if (!b) {
      b.reset(new T[kSize * kSize * kSize]);
      std::fill(b.get(), b.get() + kSize * kSize * kSize, empty_);
    }
    return b[local(i, j, k)];
  }
  // Calls f(i, j, k, value&) for every grid voxel of every allocated brick,
  // brick by brick, in the brick layers [layer0, layer1) (z / kSize).
  int layers() const { return bdims_.z(); }  // brick layers along z

  template <class F>
  void forEach(F&& f, int layer0 = 0, int layer1 = -1) {
    if (layer1 < 0) layer1 = bdims_.z();
    for (int bk = layer0; bk < layer1; ++bk)
      for (int bj = 0; bj < bdims_.y(); ++bj)
        for (int bi = 0; bi < bdims_.x(); ++bi) {
          auto& b = bricks_[bi + std::int64_t(bdims_.x()) * (bj + std::int64_t(bdims_.y()) * bk)];
          if (!b) continue;
          for (int n = 0; n < kSize * kSize * kSize; ++n) {
            const int i = (bi << kBits) | (n & kMask), j = (bj << kBits) | ((n >> kBits) & kMask),
                      k = (bk << kBits) | (n >> (2 * kBits));
            if (i < dims_.x() && j < dims_.y() && k < dims_.z()) f(i, j, k, b[n]);
          }
        }
  }

 private:
  std::size_t brick(int i, int j, int k) const {
    CHECK(i >= 0 && j >= 0 && k >= 0 && i < dims_.x() && j < dims_.y() && k < dims_.z());
    return std::size_t((i >> kBits) + std::int64_t(bdims_.x()) *
                                          ((j >> kBits) + std::int64_t(bdims_.y()) * (k >> kBits)));
  }
  static int local(int i, int j, int k) {
    return (i & kMask) | ((j & kMask) << kBits) | ((k & kMask) << (2 * kBits));
  }

  T empty_;
  Eigen::Vector3i dims_;                      // voxels per axis
  Eigen::Vector3i bdims_;                     // bricks per axis
  std::vector<std::unique_ptr<T[]>> bricks_;  // (bdims.prod()) null where never written
};

}  // namespace endoguide
