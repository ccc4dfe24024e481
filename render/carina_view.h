#pragma once
// Rotation zero (Section 3.2.3): the roll of a view at which the main carina
// appears vertical, i.e. the two main-bronchus openings lie side by side on
// a horizontal line. Found two independent ways: from the anatomy (the main
// bronchi's centerlines projected into the view) and from the rendered depth
// image (the two lumen openings beyond the carina ridge, OpenCV).
//
// Sign convention: a roll of +r degrees turns the camera (the shaft) by r
// about its viewing axis, right-handed about +z: clockwise as seen by the
// operator looking along the view; the picture then turns counter-clockwise
// by r. Rolls are in (-90, 90]: the smaller turn (the carina line has no
// direction).
#include <Eigen/Core>
#include <array>
#include <opencv2/core.hpp>
#include <optional>
#include <string>

#include "model/anatomy/airway.h"
#include "render/camera.h"

namespace endoguide {

struct CarinaOpenings {
  std::array<Eigen::Vector2d, 2> centers;  // pixels (column, row) of the two openings
  double rollDeg = 0;                      // roll that puts them side by side, deg, (-90, 90]
};

// Wraps an angle to (-90, 90] deg.
double wrapRoll(double deg);

// Roll that makes the line through two image points horizontal.
double rollToHorizontal(const Eigen::Vector2d& a, const Eigen::Vector2d& b);

// From the anatomy: each main bronchus's centerline (beyond its first
// radius, where its opening is) sampled and projected; the centroids of the
// projections. nullopt if the airway has no carina or a bronchus is not in front.
std::optional<CarinaOpenings> geometricCarinaRoll(const Airway& airway, const Camera& camera,
                                                  int width, int height);

// From a rendered depth image (mm, +inf where nothing was hit): the
// smallest depth threshold beyond which the far region splits into exactly
// two large blobs (the two openings separated by the ridge); their
// centroids. nullopt if no threshold gives two openings.
std::optional<CarinaOpenings> imageCarinaRoll(const cv::Mat& depth);

// A camera on the trachea axis `backMm` proximal of the carina ridge, looking
// along the axis, image up `up` (made perpendicular to the axis).
Camera tracheaCamera(const Landmarks& landmarks, double backMm, const Eigen::Vector3d& up,
                     double fovDeg = 120);

// Draws a vertical reference line (through `lineColumn`, or the image
// centre if < 0), the two opening centres, each with its label if given
// (e.g. "R", "L": the patient's side of each main bronchus), and a caption
// into a BGR picture.
void drawCarinaOverlay(cv::Mat& bgr, const std::optional<CarinaOpenings>& openings,
                       const std::string& caption, double lineColumn = -1,
                       const std::array<std::string, 2>& labels = {});

// Which of the two main bronchi is the patient's right one: the one whose
// direction points more toward LPS -x (DICOM LPS: +x = the patient's left).
int rightMainBronchus(const Landmarks& landmarks);

}  // namespace endoguide
