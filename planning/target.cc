#include "planning/target.h"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <random>
#include <stdexcept>

#include "model/ct/ct_io.h"
#include "model/ct/ct_lesion.h"

namespace endoguide {

std::vector<Eigen::Vector3d> sampleEllipsoid(const TargetEllipsoid& e) {
  std::mt19937_64 rng(e.seed);
  std::vector<Eigen::Vector3d> out;
  out.reserve(e.points);
  while (int(out.size()) < e.points) {
    Eigen::Vector3d u;
    for (int a = 0; a < 3; ++a) u[a] = 2 * unitFromBits(rng()) - 1;
    if (u.squaredNorm() > 1) continue;  // rejection: uniform in the unit ball
    out.push_back(e.center + e.axes * e.semiAxes.cwiseProduct(u));
  }
  return out;
}

namespace {

// Crossings of the ray p + s (1, 0, 0), s > 0, with the mesh (Moller-Trumbore).
int crossings(const TriangleMesh& mesh, const Eigen::Vector3d& p) {
  const Eigen::Vector3d dir(1, 0, 0);
  int n = 0;
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const Eigen::Vector3d a = mesh.vertices[t[0]].cast<double>();
    const Eigen::Vector3d e1 = mesh.vertices[t[1]].cast<double>() - a;
    const Eigen::Vector3d e2 = mesh.vertices[t[2]].cast<double>() - a;
    const Eigen::Vector3d h = dir.cross(e2);
    const double det = e1.dot(h);
    if (std::abs(det) < 1e-14) continue;
    const Eigen::Vector3d s = p - a;
    const double u = s.dot(h) / det;
    if (u < 0 || u > 1) continue;
    const Eigen::Vector3d q = s.cross(e1);
    const double v = dir.dot(q) / det;
    if (v < 0 || u + v > 1) continue;
    if (e2.dot(q) / det > 0) ++n;
  }
  return n;
}

}  // namespace

std::vector<Eigen::Vector3d> sampleInsideMesh(const TriangleMesh& mesh, int points,
                                              std::uint64_t seed) {
  if (mesh.empty()) throw std::invalid_argument("the target mesh has no triangles");
  const Eigen::AlignedBox3f box = mesh.bounds();
  const Eigen::Vector3d lo = box.min().cast<double>(), size = box.sizes().cast<double>();
  std::mt19937_64 rng(seed);
  std::vector<Eigen::Vector3d> out;
  out.reserve(points);
  const long maxTries = 200L * points + 10000;
  for (long tries = 0; int(out.size()) < points; ++tries) {
    if (tries > maxTries) throw std::invalid_argument("the target mesh encloses no volume");
    Eigen::Vector3d p;
    for (int a = 0; a < 3; ++a) p[a] = lo[a] + size[a] * unitFromBits(rng());
    if (crossings(mesh, p) % 2 == 1) out.push_back(p);
  }
  return out;
}

std::vector<Eigen::Vector3d> sampleInsideVoxels(const std::vector<Eigen::Vector3d>& centres,
                                                const Eigen::Matrix3d& edges, int points,
                                                std::uint64_t seed) {
  if (centres.empty()) throw std::invalid_argument("the lesion has no voxels");
  std::mt19937_64 rng(seed);
  std::vector<Eigen::Vector3d> out;
  out.reserve(std::size_t(points));
  while (int(out.size()) < points) {
    const std::size_t v = std::size_t(unitFromBits(rng()) * double(centres.size()));
    Eigen::Vector3d u;
    for (int a = 0; a < 3; ++a) u[a] = unitFromBits(rng()) - 0.5;
    out.push_back(centres[std::min(v, centres.size() - 1)] + edges * u);
  }
  return out;
}

std::vector<Eigen::Vector3d> lesionTargetPoints(const std::string& ctPath,
                                                const Eigen::Vector3d& seedMm, double loHu,
                                                double hiHu, int points, std::uint64_t seed) {
  const CtVolume ct = readCtVolume(ctPath);
  LesionOptions o;
  o.loHu = loHu, o.hiHu = hiHu;
  const SegmentedLesion lesion = segmentLesion(ct, seedMm, o);
  return sampleInsideVoxels(lesion.points, ct.direction * ct.spacing.asDiagonal(), points, seed);
}

}  // namespace endoguide

namespace endoguide {

TargetMetrics targetMetrics(const std::vector<Eigen::Vector3d>& points) {
  TargetMetrics m;
  if (points.size() < 4) return m;
  for (const auto& p : points) m.centre += p / double(points.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : points) cov += (p - m.centre) * (p - m.centre).transpose();
  cov /= double(points.size());
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  const Eigen::Vector3d semi = (5 * eig.eigenvalues().cwiseMax(0)).cwiseSqrt();  // ascending
  m.diametersMm = 2 * Eigen::Vector3d(semi[2], semi[1], semi[0]);
  m.volumeMl = 4.0 / 3.0 * M_PI * semi.prod() / 1000;
  // The solid ellipsoid is x^T Q x <= 1 with Q = (5 cov)^-1; its z = 0 section
  // is the top-left 2 x 2 block, whose largest eigenvalue gives the short axis.
  if (semi.minCoeff() > 0) {
    const Eigen::Matrix3d q = (5 * cov).inverse();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> axial(q.topLeftCorner<2, 2>());
    m.shortAxisMm = 2 / std::sqrt(axial.eigenvalues()[1]);
  }
  return m;
}

}  // namespace endoguide
