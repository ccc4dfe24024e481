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

void squaredDistanceTransform(std::vector<float>& f, const Eigen::Vector3i& dims,
                              const Eigen::Vector3d& spacing, int threads) {
  const std::int64_t stride[3] = {1, dims.x(), std::int64_t(dims.x()) * dims.y()};
  for (int axis = 0; axis < 3; ++axis) {
    const int n = dims[axis];
    const int a1 = axis == 0 ? 1 : 0, a2 = axis == 2 ? 1 : 2;
    const std::int64_t lines = std::int64_t(dims[a1]) * dims[a2];
    const double s2 = spacing[axis] * spacing[axis];
    parallelFor(lines, threads, [&](std::int64_t l0, std::int64_t l1) {
      std::vector<float> in(static_cast<std::size_t>(n)), out(static_cast<std::size_t>(n));
      std::vector<int> v(static_cast<std::size_t>(n));
      std::vector<double> z(static_cast<std::size_t>(n) + 1);
      for (std::int64_t l = l0; l < l1; ++l) {
        const std::int64_t base = (l % dims[a1]) * stride[a1] + (l / dims[a1]) * stride[a2];
        for (int i = 0; i < n; ++i) in[std::size_t(i)] = f[std::size_t(base + i * stride[axis])];
        transform1d(in.data(), n, s2, out.data(), v.data(), z.data());
        for (int i = 0; i < n; ++i) f[std::size_t(base + i * stride[axis])] = out[std::size_t(i)];
      }
    });
  }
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
  std::vector<float> toInside(static_cast<std::size_t>(n)), toOutside(static_cast<std::size_t>(n));
  for (int k = 0; k < sdf.dims.z(); ++k)
    for (int j = 0; j < sdf.dims.y(); ++j)
      for (int i = 0; i < sdf.dims.x(); ++i) {
        const Eigen::Vector3i v = sdf.lo + Eigen::Vector3i(i, j, k);
        const bool inVolume = (v.array() >= 0).all() && (v.array() < ct.dims.array()).all();
        const bool in = inVolume && mask[std::size_t(ct.index(v.x(), v.y(), v.z()))];
        const std::size_t at =
            std::size_t(i + std::int64_t(sdf.dims.x()) * (j + std::int64_t(sdf.dims.y()) * k));
        toInside[at] = in ? 0.0f : kInf;
        toOutside[at] = in ? kInf : 0.0f;
      }
  squaredDistanceTransform(toInside, sdf.dims, ct.spacing);
  squaredDistanceTransform(toOutside, sdf.dims, ct.spacing);
  const float half = float(0.5 * ct.spacing.minCoeff());
  sdf.values.resize(static_cast<std::size_t>(n));
  for (std::size_t i = 0; i < sdf.values.size(); ++i) {
    const float d =
        toInside[i] == 0 ? -(std::sqrt(toOutside[i]) - half) : std::sqrt(toInside[i]) - half;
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
  SdfGrid grid;
  grid.spacing = spacing;
  grid.band = sdf.band;
  grid.origin = box.min();
  grid.dims = (box.sizes() / spacing).array().floor().cast<int>() + 1;
  grid.values.assign(std::size_t(grid.dims.cast<std::int64_t>().prod()), sdf.band);
  const Eigen::Matrix3d indexFromWorld = (ct.direction * ct.spacing.asDiagonal()).inverse();
  const Eigen::Vector3d lo = sdf.lo.cast<double>();
  const std::int64_t sx = 1, sy = sdf.dims.x(), sz = std::int64_t(sdf.dims.x()) * sdf.dims.y();
  parallelFor(grid.dims.z(), 0, [&](std::int64_t k0, std::int64_t k1) {
    for (int k = int(k0); k < int(k1); ++k)
      for (int j = 0; j < grid.dims.y(); ++j)
        for (int i = 0; i < grid.dims.x(); ++i) {
          const Eigen::Vector3d g = indexFromWorld * (grid.voxelCenter(i, j, k) - ct.origin) - lo;
          const Eigen::Vector3i c = g.array().floor().cast<int>();
          if ((c.array() < 0).any() || (c.array() + 1 >= sdf.dims.array()).any()) continue;
          const Eigen::Vector3f t = (g - c.cast<double>()).cast<float>();
          const float* p = sdf.values.data() + c.x() + sy * c.y() + sz * c.z();
          const float c00 = p[0] + t.x() * (p[sx] - p[0]),
                      c10 = p[sy] + t.x() * (p[sy + sx] - p[sy]);
          const float c01 = p[sz] + t.x() * (p[sz + sx] - p[sz]);
          const float c11 = p[sz + sy] + t.x() * (p[sz + sy + sx] - p[sz + sy]);
          const float c0 = c00 + t.y() * (c10 - c00), c1 = c01 + t.y() * (c11 - c01);
          grid.values[std::size_t(grid.index(i, j, k))] = c0 + t.z() * (c1 - c0);
        }
  });
  return grid;
}

}  // namespace endoguide
