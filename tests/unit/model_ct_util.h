#pragma once
// Synthetic CTs shared by the CT tests (built once per test binary).
#include "model/anatomy/branch_table.h"
#include "model/anatomy/phantoms.h"
#include "model/ct/synthetic_ct.h"

namespace endoguide::testing {

// The real tree to generation 6 at 0.8 mm (the accuracy case).
inline const SyntheticCt& syntheticCt08() {
  static const SyntheticCt s = [] {
    SyntheticCtOptions o;
    o.spacing = 0.8;
    o.maxGeneration = 6;
    return makeSyntheticCt(readBranchTable(builtinTreePath()), o);
  }();
  return s;
}

// A small noisy volume, half air: for reader and writer round trips.
inline CtVolume smallVolume(const Eigen::Vector3i& dims, const Eigen::Matrix3d& direction) {
  CtVolume ct;
  ct.source = "small";
  ct.dims = dims;
  ct.spacing = Eigen::Vector3d(0.7, 0.9, 1.3);
  ct.origin = Eigen::Vector3d(-12.5, 30.25, 101);
  ct.direction = direction;
  ct.hu.resize(std::size_t(ct.voxels()));
  for (std::int64_t i = 0; i < ct.voxels(); ++i)
    ct.hu[std::size_t(i)] = std::int16_t(i % 2 ? -1000 + (i * 37) % 50 : (i * 7919) % 1400 - 300);
  return ct;
}

}  // namespace endoguide::testing
