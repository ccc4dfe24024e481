#include "render/camera.h"

#include <algorithm>
#include <cmath>

#include "model/geometry/rotation_between.h"

namespace endoguide {

namespace {

constexpr double kDegToRad = M_PI / 180.0;

// Point and unit tangent at arc length s along a polyline.
void pointAt(const std::vector<Eigen::Vector3d>& pts, const std::vector<double>& arc, double s,
             Eigen::Vector3d* p, Eigen::Vector3d* t) {
  s = std::clamp(s, 0.0, arc.back());
  std::size_t i = std::upper_bound(arc.begin(), arc.end(), s) - arc.begin();
  i = std::clamp<std::size_t>(i, 1, pts.size() - 1);
  const double len = arc[i] - arc[i - 1];
  const double f = len > 0 ? (s - arc[i - 1]) / len : 0;
  *p = pts[i - 1] + f * (pts[i] - pts[i - 1]);
  *t = (pts[i] - pts[i - 1]).normalized();
}

}  // namespace

Camera Camera::rolled(double deg) const {
  Camera c = *this;
  c.worldFromCamera.linear() =
      worldFromCamera.linear() *
      Eigen::AngleAxisd(deg * kDegToRad, Eigen::Vector3d::UnitZ()).matrix();
  return c;
}

Eigen::Vector2d tanHalfExtents(const Camera& camera, int width, int height) {
  const double diag = std::hypot(double(width), double(height));
  const double t = std::tan(0.5 * camera.fovDeg * kDegToRad);
  return {t * width / diag, t * height / diag};
}

Eigen::Matrix4f viewMatrix(const Camera& camera) {
  // eye = (right, up, -forward) = (y_c, x_c, -z_c).
  Eigen::Matrix4d eyeFromCamera = Eigen::Matrix4d::Zero();
  eyeFromCamera(0, 1) = 1;
  eyeFromCamera(1, 0) = 1;
  eyeFromCamera(2, 2) = -1;
  eyeFromCamera(3, 3) = 1;
  return (eyeFromCamera * camera.worldFromCamera.inverse().matrix()).cast<float>();
}

Eigen::Matrix4f projectionMatrix(const Camera& camera, int width, int height) {
  const double n = camera.nearMm, f = camera.farMm;
  Eigen::Matrix4d p = Eigen::Matrix4d::Zero();
  if (camera.orthoHeight > 0) {
    const double h = 0.5 * camera.orthoHeight, w = h * width / height;
    p(0, 0) = 1 / w;
    p(1, 1) = 1 / h;
    p(2, 2) = -2 / (f - n);
    p(2, 3) = -(f + n) / (f - n);
    p(3, 3) = 1;
  } else {
    const Eigen::Vector2d t = tanHalfExtents(camera, width, height);
    p(0, 0) = 1 / t.x();
    p(1, 1) = 1 / t.y();
    p(2, 2) = -(f + n) / (f - n);
    p(2, 3) = -2 * f * n / (f - n);
    p(3, 2) = -1;
  }
  p.row(1) *= -1;  // row 0 of the read-back image is the top of the picture
  return p.cast<float>();
}

std::optional<Eigen::Vector2d> projectToPixel(const Camera& camera, int width, int height,
                                              const Eigen::Vector3d& world) {
  const Eigen::Vector3d c = camera.worldFromCamera.inverse() * world;
  double right, up;
  if (camera.orthoHeight > 0) {
    const double h = 0.5 * camera.orthoHeight, w = h * width / height;
    right = c.y() / w;
    up = c.x() / h;
  } else {
    if (c.z() < camera.nearMm) return std::nullopt;
    const Eigen::Vector2d t = tanHalfExtents(camera, width, height);
    right = c.y() / c.z() / t.x();
    up = c.x() / c.z() / t.y();
  }
  return Eigen::Vector2d(0.5 * width * (1 + right), 0.5 * height * (1 - up));
}

Camera lookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target, const Eigen::Vector3d& up,
              double fovDeg) {
  Camera c;
  const Eigen::Vector3d z = (target - eye).normalized();
  Eigen::Vector3d x = up - up.dot(z) * z;
  x = x.norm() > 1e-9 ? x.normalized() : defaultUp(z);
  c.worldFromCamera.linear().col(0) = x;
  c.worldFromCamera.linear().col(1) = z.cross(x);
  c.worldFromCamera.linear().col(2) = z;
  c.worldFromCamera.translation() = eye;
  c.fovDeg = fovDeg;
  return c;
}

Camera tipCamera(const InstrumentShape& shape, double fovDeg, double distortion) {
  Camera c;
  c.worldFromCamera = shape.worldFromTip();
  c.fovDeg = fovDeg;
  c.distortion = distortion;
  return c;
}

Camera frameRegion(const Eigen::AlignedBox3d& box, const Eigen::Vector3d& viewDirection,
                   const Eigen::Vector3d& up, int width, int height, bool orthographic,
                   double margin) {
  const Eigen::Vector3d center = box.center();
  const double radius = 0.5 * box.diagonal().norm();
  Camera probe = lookAt(center - viewDirection.normalized(), center, up, 30);
  // Extent of the box's corners across the image, in the camera's (up, right).
  double maxUp = 0, maxRight = 0;
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d c = probe.worldFromCamera.linear().transpose() *
                              (box.corner(Eigen::AlignedBox3d::CornerType(i)) - center);
    maxUp = std::max(maxUp, std::abs(c.x()));
    maxRight = std::max(maxRight, std::abs(c.y()));
  }
  const double aspect = double(width) / height;
  const double halfHeight = margin * std::max(maxUp, maxRight / aspect);
  Camera c = probe;
  if (orthographic) {
    c.orthoHeight = 2 * halfHeight;
    c.worldFromCamera.translation() = center - viewDirection.normalized() * (radius + 10);
    c.nearMm = 1;
    c.farMm = 2 * radius + 20;
    return c;
  }
  const Eigen::Vector2d t = tanHalfExtents(c, width, height);
  const double distance = halfHeight / t.y() + radius;
  c.worldFromCamera.translation() = center - viewDirection.normalized() * distance;
  c.nearMm = std::max(1.0, distance - radius - 10);
  c.farMm = distance + radius + 10;
  return c;
}

std::vector<Camera> routeCameras(const Route& route, int count, const Eigen::Vector3d& up0,
                                 double fovDeg, double lookAhead) {
  std::vector<double> arc(route.points.size(), 0.0);
  for (std::size_t i = 1; i < arc.size(); ++i)
    arc[i] = arc[i - 1] + (route.points[i] - route.points[i - 1]).norm();
  const double total = arc.back();
  std::vector<Camera> cameras;
  Eigen::Vector3d up = up0, p, t, q, tq;
  for (int k = 0; k < count; ++k) {
    const double s = count > 1 ? total * k / (count - 1) : 0;
    pointAt(route.points, arc, s, &p, &t);
    // Look toward a point ahead; at the end, along the last segment.
    pointAt(route.points, arc, s + lookAhead, &q, &tq);
    Eigen::Vector3d z = (q - p).norm() > 1e-6 ? (q - p).normalized() : t;
    if (!cameras.empty()) {  // parallel transport of up: rotate by the change in direction
      const Eigen::Vector3d z0 = cameras.back().forward();
      up = rotationBetween(z0, z) * cameras.back().up();
    }
    Camera c = lookAt(p, p + z, up, fovDeg);
    c.nearMm = 0.3;
    cameras.push_back(c);
  }
  return cameras;
}

Eigen::Vector3d defaultUp(const Eigen::Vector3d& axis) {
  const Eigen::Vector3d a = axis.normalized();
  Eigen::Index i;
  a.cwiseAbs().minCoeff(&i);
  Eigen::Vector3d e = Eigen::Vector3d::Unit(i);
  return (e - e.dot(a) * a).normalized();
}

}  // namespace endoguide
