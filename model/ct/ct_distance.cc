#include "model/ct/ct_distance.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

#include "model/base/parallel_tasks.h"

namespace endoguide {

namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

// f(begin, end) over [0, n) in up to 64 chunks on the shared pool; every
// line is transformed alone, so the thread count changes nothing.
template <typename F>
void parallelFor(std::int64_t n, int threads, F&& f) {
  const int chunks = int(std::clamp<std::int64_t>(n, 1, 64));
  parallelTasks(chunks, threads, [&](int t, int) { f(n * t / chunks, n * (t + 1) / chunks); });
}

// 1D: d[q] = min_p f[p] + (s (q - p))^2, lower envelope of parabolas.
void transform1d(const float* f, int n, double s2, float* d, int* v, double* z) {
  int k = -1;
  for (int q = 0; q < n; ++q) {
    if (f[q] == kInf) continue;
    const double fq = double(f[q]) + s2 * double(q) * q;
    double x = -std::numeric_limits<double>::infinity();
    while (k >= 0) {
      const int p = v[k];
      x = (fq - (double(f[p]) + s2 * double(p) * p)) / (2 * s2 * (q - p));
      if (x <= z[k])
        --k;
      else
        break;
    }
    if (k < 0) x = -std::numeric_limits<double>::infinity();
    ++k;
    v[k] = q, z[k] = x, z[k + 1] = std::numeric_limits<double>::infinity();
  }
  if (k < 0) {
    std::fill(d, d + n, kInf);
    return;
  }
  int j = 0;
  for (int q = 0; q < n; ++q) {
    while (z[j + 1] < q) ++j;
    const double dq = q - v[j];
    d[q] = float(s2 * dq * dq + f[v[j]]);
  }
}

}  // namespace

namespace {

// One axis of the transform. Lines across x are done kBlock at a time (one
// cache line of each of their voxels per read); a line without a finite
// value is left as it is (all inf). Values >= cap become inf afterwards.
constexpr int kBlock = 16;

void transformAxis(std::vector<float>& f, const Eigen::Vector3i& dims, double s2, int axis,
                   float cap, int threads) {
  const std::int64_t stride[3] = {1, dims.x(), std::int64_t(dims.x()) * dims.y()};
  const int n = dims[axis];
  const int a1 = axis == 0 ? 1 : 0, a2 = axis == 2 ? 1 : 2;
  const int width = axis == 0 ? 1 : kBlock;  // lines per block, adjacent in a1 (x)
  const std::int64_t across = (dims[a1] + width - 1) / width;
  parallelFor(across * dims[a2], threads, [&](std::int64_t b0, std::int64_t b1) {
    std::vector<float> in(std::size_t(n) * width), out(static_cast<std::size_t>(n));
    std::vector<int> v(static_cast<std::size_t>(n));
    std::vector<double> z(static_cast<std::size_t>(n) + 1);
    for (std::int64_t b = b0; b < b1; ++b) {
      const int first = int(b % across) * width, lines = std::min(width, dims[a1] - first);
      const std::int64_t base = first * stride[a1] + (b / across) * stride[a2];
      for (int i = 0; i < n; ++i) {
        const float* src = f.data() + base + i * stride[axis];
        for (int l = 0; l < lines; ++l) in[std::size_t(l) * n + i] = src[l * stride[a1]];
      }
      for (int l = 0; l < lines; ++l) {
        const float* line = in.data() + std::size_t(l) * n;
        if (std::all_of(line, line + n, [](float x) { return x == kInf; })) continue;
        transform1d(line, n, s2, out.data(), v.data(), z.data());
        float* dst = f.data() + base + l * stride[a1];
        for (int i = 0; i < n; ++i) {
          const float d = out[std::size_t(i)];
          dst[i * stride[axis]] = d >= cap ? kInf : d;
        }
      }
    }
  });
}

}  // namespace

void squaredDistanceTransform(std::vector<float>& f, const Eigen::Vector3i& dims,
                              const Eigen::Vector3d& spacing, int threads, float cap) {
  for (int axis = 0; axis < 3; ++axis)
    transformAxis(f, dims, spacing[axis] * spacing[axis], axis, cap, threads);
}

VoxelSdf maskDistance(const std::vector<std::uint8_t>& mask, const CtVolume& ct,
                      const Eigen::Vector3i& lo, const Eigen::Vector3i& hi, float band,
                      bool smooth) {
  VoxelSdf sdf;
  sdf.band = band;
  Eigen::Vector3i margin;
  for (int a = 0; a < 3; ++a) margin[a] = int(std::ceil(band / ct.spacing[a])) + 2;
  sdf.lo = lo - margin;
  sdf.dims = hi - lo + 2 * margin + Eigen::Vector3i::Ones();
  const std::int64_t n = sdf.dims.cast<std::int64_t>().prod();
  const std::int64_t sy = sdf.dims.x(), sz = std::int64_t(sdf.dims.x()) * sdf.dims.y();
  std::vector<std::uint8_t> in(static_cast<std::size_t>(n), 0);
  for (int k = 0; k < sdf.dims.z(); ++k)
    for (int j = 0; j < sdf.dims.y(); ++j) {
      const Eigen::Vector3i v = sdf.lo + Eigen::Vector3i(0, j, k);
      if (v.y() < 0 || v.z() < 0 || v.y() >= ct.dims.y() || v.z() >= ct.dims.z()) continue;
      for (int i = std::max(0, -v.x()); i < sdf.dims.x() && v.x() + i < ct.dims.x(); ++i)
        in[std::size_t(i + sy * j + sz * k)] = mask[std::size_t(ct.index(v.x() + i, v.y(), v.z()))];
    }
  // Distances to the mask for the voxels outside; to the background for the
  // voxels inside, from the background voxels next to the mask only (the
  // nearest background voxel of an inside voxel is always one of them). Both
  // only up to where the band clamps them (a margin of two voxels beyond).
  const float half = float(0.5 * ct.spacing.minCoeff());
  const float cap = float(std::pow(double(band) + half + 2 * ct.spacing.maxCoeff(), 2));
  std::vector<float> toInside(static_cast<std::size_t>(n)), toOutside(static_cast<std::size_t>(n));
  for (int k = 0; k < sdf.dims.z(); ++k)
    for (int j = 0; j < sdf.dims.y(); ++j)
      for (int i = 0; i < sdf.dims.x(); ++i) {
        const std::int64_t at = i + sy * j + sz * k;
        const bool inside = in[std::size_t(at)];
        toInside[std::size_t(at)] = inside ? 0.0f : kInf;
        const bool shell = !inside && ((i > 0 && in[std::size_t(at - 1)]) ||
                                       (i + 1 < sdf.dims.x() && in[std::size_t(at + 1)]) ||
                                       (j > 0 && in[std::size_t(at - sy)]) ||
                                       (j + 1 < sdf.dims.y() && in[std::size_t(at + sy)]) ||
                                       (k > 0 && in[std::size_t(at - sz)]) ||
                                       (k + 1 < sdf.dims.z() && in[std::size_t(at + sz)]));
        toOutside[std::size_t(at)] = shell ? 0.0f : kInf;
      }
  squaredDistanceTransform(toInside, sdf.dims, ct.spacing, 0, cap);
  squaredDistanceTransform(toOutside, sdf.dims, ct.spacing, 0, cap);
  sdf.values.resize(static_cast<std::size_t>(n));
  for (std::size_t i = 0; i < sdf.values.size(); ++i) {
    const float d = in[i] ? -(std::sqrt(toOutside[i]) - half) : std::sqrt(toInside[i]) - half;
    sdf.values[i] = std::clamp(d, -band, band);
  }
  if (smooth) {
    const std::int64_t stride[3] = {1, sdf.dims.x(), std::int64_t(sdf.dims.x()) * sdf.dims.y()};
    for (int axis = 0; axis < 3; ++axis) {
      const int len = sdf.dims[axis];
      const int a1 = axis == 0 ? 1 : 0, a2 = axis == 2 ? 1 : 2;
      parallelFor(std::int64_t(sdf.dims[a1]) * sdf.dims[a2], 0,
                  [&](std::int64_t l0, std::int64_t l1) {
                    std::vector<float> line(static_cast<std::size_t>(len));
                    for (std::int64_t l = l0; l < l1; ++l) {
                      const std::int64_t base =
                          (l % sdf.dims[a1]) * stride[a1] + (l / sdf.dims[a1]) * stride[a2];
                      for (int i = 0; i < len; ++i)
                        line[std::size_t(i)] = sdf.values[std::size_t(base + i * stride[axis])];
                      for (int i = 1; i + 1 < len; ++i)
                        sdf.values[std::size_t(base + i * stride[axis])] =
                            0.25f * line[std::size_t(i - 1)] + 0.5f * line[std::size_t(i)] +
                            0.25f * line[std::size_t(i + 1)];
                    }
                  });
    }
  }
  return sdf;
}

SdfGrid resampleToWorld(const VoxelSdf& sdf, const CtVolume& ct, double spacing) {
  Eigen::AlignedBox3d box;
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector3d corner((c & 1) ? sdf.dims.x() - 1 : 0, (c & 2) ? sdf.dims.y() - 1 : 0,
                                 (c & 4) ? sdf.dims.z() - 1 : 0);
    box.extend(ct.world(sdf.lo.cast<double>() + corner));
  }
  // Bricks: only those near the band get values (the voxel SDF, in the CT's
  // own frame, is dense: the CT's box, 20 M voxels for a CT airway).
  SdfGrid grid = makeGridAt(box.min(), spacing,
                            (box.sizes() / spacing).array().floor().cast<int>() + 1, sdf.band);
  const Eigen::Matrix3d indexFromWorld = (ct.direction * ct.spacing.asDiagonal()).inverse();
  const Eigen::Vector3d lo = sdf.lo.cast<double>();
  const std::int64_t sx = 1, sy = sdf.dims.x(), sz = std::int64_t(sdf.dims.x()) * sdf.dims.y();
  // Blocks of kCell^3 interpolation cells with a corner inside the band: a
  // cell whose eight corners are all +band interpolates to +band exactly,
  // which the grid already holds.
  constexpr int kCell = 8;
  const Eigen::Vector3i blocks = (sdf.dims.array() + kCell - 1) / kCell;
  std::vector<std::uint8_t> near(std::size_t(blocks.cast<std::int64_t>().prod()), 0);
  auto blockOf = [&](const Eigen::Vector3i& c) {
    return std::size_t(c.x() / kCell +
                       blocks.x() * (std::int64_t(c.y() / kCell) + blocks.y() * (c.z() / kCell)));
  };
  for (int k = 0; k < sdf.dims.z(); ++k)
    for (int j = 0; j < sdf.dims.y(); ++j)
      for (int i = 0; i < sdf.dims.x(); ++i) {
        if (sdf.values[std::size_t(i + sy * j + sz * k)] == sdf.band) continue;
        for (int e = 0; e < 8; ++e) {  // the cells with this voxel as a corner
          const Eigen::Vector3i c(i - (e & 1), j - (e >> 1 & 1), k - (e >> 2 & 1));
          if ((c.array() >= 0).all()) near[blockOf(c)] = 1;
        }
      }
  // The grid's blocks (kCell^3 grid voxels) that can map into a near block,
  // from the world box of each near block (one voxel of margin for rounding).
  const Eigen::Vector3i gridBlocks = (grid.dims.array() + kCell - 1) / kCell;
  std::vector<std::uint8_t> gridNear(std::size_t(gridBlocks.cast<std::int64_t>().prod()), 0);
  const Eigen::Matrix3d worldFromIndex = ct.direction * ct.spacing.asDiagonal();
  for (int bk = 0; bk < blocks.z(); ++bk)
    for (int bj = 0; bj < blocks.y(); ++bj)
      for (int bi = 0; bi < blocks.x(); ++bi) {
        if (!near[blockOf(Eigen::Vector3i(bi, bj, bk) * kCell)]) continue;
        Eigen::AlignedBox3d w;
        for (int c = 0; c < 8; ++c) {
          const Eigen::Vector3d v =
              lo + kCell * Eigen::Vector3d(bi + (c & 1), bj + (c >> 1 & 1), bk + (c >> 2 & 1));
          w.extend(ct.origin + worldFromIndex * v);
        }
        const Eigen::Vector3i
            g0 = (((w.min() - grid.origin) / spacing).array().floor() - 1).cast<int>().max(0),
            g1 = (((w.max() - grid.origin) / spacing).array().ceil() + 1)
                     .cast<int>()
                     .min(grid.dims.array() - 1);
        for (int k = g0.z() / kCell; k <= g1.z() / kCell; ++k)
          for (int j = g0.y() / kCell; j <= g1.y() / kCell; ++j)
            for (int i = g0.x() / kCell; i <= g1.x() / kCell; ++i)
              gridNear[std::size_t(i + gridBlocks.x() * (std::int64_t(j) + gridBlocks.y() * k))] =
                  1;
      }
  parallelFor(grid.dims.z(), 0, [&](std::int64_t k0, std::int64_t k1) {
    for (int k = int(k0); k < int(k1); ++k)
      for (int j = 0; j < grid.dims.y(); ++j)
        for (int i = 0; i < grid.dims.x(); ++i) {
          if (!gridNear[std::size_t(i / kCell + gridBlocks.x() * (std::int64_t(j / kCell) +
                                                                  gridBlocks.y() * (k / kCell)))])
            continue;
          const Eigen::Vector3d g = indexFromWorld * (grid.voxelCenter(i, j, k) - ct.origin) - lo;
          const Eigen::Vector3i c = g.array().floor().cast<int>();
          if ((c.array() < 0).any() || (c.array() + 1 >= sdf.dims.array()).any()) continue;
          if (!near[blockOf(c)]) continue;
          const Eigen::Vector3f t = (g - c.cast<double>()).cast<float>();
          const float* p = sdf.values.data() + c.x() + sy * c.y() + sz * c.z();
          const float c00 = p[0] + t.x() * (p[sx] - p[0]),
                      c10 = p[sy] + t.x() * (p[sy + sx] - p[sy]);
          const float c01 = p[sz] + t.x() * (p[sz + sx] - p[sz]);
          const float c11 = p[sz + sy] + t.x() * (p[sz + sy + sx] - p[sz + sy]);
          const float c0 = c00 + t.y() * (c10 - c00), c1 = c01 + t.y() * (c11 - c01);
          grid.set(i, j, k, c0 + t.z() * (c1 - c0));
        }
  });
  grid.prune();
  return grid;
}

}  // namespace endoguide
