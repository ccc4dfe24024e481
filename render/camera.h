#pragma once
// Cameras. The camera frame follows the tip frame (DESIGN.md): it looks
// along +z, image up is +x, image right is +y. Pixels: column u to the
// right, row v down, (0, 0) the top-left corner of the top-left pixel.
#include <Eigen/Geometry>
#include <optional>
#include <vector>

#include "model/anatomy/centerline.h"
#include "model/instrument/instrument_shape.h"

namespace endoguide {

struct Camera {
  Eigen::Isometry3d worldFromCamera = Eigen::Isometry3d::Identity();  // +z forward, +x up, mm
  double fovDeg = 120;     // perspective: full field of view across the image diagonal, deg
  double orthoHeight = 0;  // > 0: orthographic, mm visible across the image height
  double nearMm = 0.5, farMm = 600;  // clip planes along +z, mm
  double distortion = 0;  // barrel distortion in [0, 1]: 0 pinhole, 1 equidistant (f-theta)

  Eigen::Vector3d position() const { return worldFromCamera.translation(); }
  Eigen::Vector3d forward() const { return worldFromCamera.linear().col(2); }
  Eigen::Vector3d up() const { return worldFromCamera.linear().col(0); }
  // The same camera turned by `deg` about its viewing axis (right-handed
  // about +z: clockwise as seen looking along the view; the picture turns
  // counter-clockwise).
  Camera rolled(double deg) const;
};

// Half-extents of the pinhole image plane at z = 1: (right, up) = tan of the half angles.
Eigen::Vector2d tanHalfExtents(const Camera& camera, int width, int height);

// Column-major 4x4 OpenGL matrices: eye from world, and clip from eye
// (with image rows flipped so that glReadPixels yields row 0 at the top).
Eigen::Matrix4f viewMatrix(const Camera& camera);
Eigen::Matrix4f projectionMatrix(const Camera& camera, int width, int height);

// Pixel position of a world point for the pinhole (undistorted) camera;
// nullopt behind the near plane.
std::optional<Eigen::Vector2d> projectToPixel(const Camera& camera, int width, int height,
                                              const Eigen::Vector3d& world);

// Camera at `eye` looking at `target`; `up` is made orthogonal to the view.
Camera lookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target, const Eigen::Vector3d& up,
              double fovDeg = 30);

// A tip camera: the second sleeve's frame at the shape's tip.
Camera tipCamera(const InstrumentShape& shape, double fovDeg = 120, double distortion = 0);

// An external camera looking along `viewDirection` at the box, far enough
// (or, if orthographic, wide enough) that the whole box fits with `margin`.
Camera frameRegion(const Eigen::AlignedBox3d& box, const Eigen::Vector3d& viewDirection,
                   const Eigen::Vector3d& up, int width, int height, bool orthographic = true,
                   double margin = 1.08);

// `count` (>= 2) cameras flying along a route from its first to its last
// point, evenly spaced by arc length, looking `lookAhead` mm ahead along the
// route; image up is carried along by parallel transport from `up0`.
std::vector<Camera> routeCameras(const Route& route, int count, const Eigen::Vector3d& up0,
                                 double fovDeg = 120, double lookAhead = 10);

// A unit vector perpendicular to `axis`: the world axis most perpendicular
// to it, made orthogonal. Used as the default image up for trachea cameras.
Eigen::Vector3d defaultUp(const Eigen::Vector3d& axis);

}  // namespace endoguide
