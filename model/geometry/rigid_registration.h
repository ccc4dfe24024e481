#pragma once
// Rigid registration of measured points (markers on a real instrument, in
// any frame) to a curve (a simulated instrument's centerline), and the
// modified Hausdorff distance between them (dissertation Section 1.5.2,
// Appendix A.2). Pure geometry: points and polylines in mm.
//
// Method: an ordered correspondence by arc length (marker i at the
// markers' own arc length sigma_i from the first marker <-> the curve
// point at o + sigma_i, for every offset o along the curve and both marker
// orders) gives Umeyama initialisations; the best few are refined by
// Levenberg-Marquardt (Eigen's unsupported module) on the point-to-curve
// residuals, an ICP with the closest points re-found at every evaluation.
#include <Eigen/Geometry>
#include <vector>

namespace endoguide {

using Points3 = std::vector<Eigen::Vector3d>;

struct PolylinePoint {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  // closest point on the polyline, mm
  double arcLengthMm = 0;                           // its arc length from the first vertex, mm
  double distanceMm = 0;                            // distance query -> point, mm
};

// Cumulative arc length at each vertex (size n, first 0), mm.
std::vector<double> arcLengths(const Points3& polyline);
// The point at arc length s (clamped to [0, length]); `arc` = arcLengths(polyline).
Eigen::Vector3d pointAtArcLength(const Points3& polyline, const std::vector<double>& arc, double s);
// Closest point of a polyline (>= 1 vertex) to q.
PolylinePoint closestPointOnPolyline(const Points3& polyline, const Eigen::Vector3d& q);
// The part of the polyline between arc lengths s0 <= s1 (end points interpolated).
Points3 subPolyline(const Points3& polyline, double s0, double s1);

// Least-squares rigid transform (no scale) with dst[i] ~ T * src[i] (Umeyama 1991).
// Needs >= 3 non-collinear points for a unique rotation.
Eigen::Isometry3d umeyamaRigid(const Points3& src, const Points3& dst);

struct CurveRegistrationOptions {
  double offsetStepMm = 2.0;  // spacing of the tried arc-length offsets o, mm
  int refineBest = 4;         // initialisations refined by Levenberg-Marquardt
  int maxFunctionEvals = 4000;
};

struct CurveRegistration {
  Eigen::Isometry3d curveFromPoints =
      Eigen::Isometry3d::Identity();  // maps points into the curve's frame
  double rmsMm = 0;         // sqrt(mean squared point-to-curve distance) after the fit, mm
  double initialRmsMm = 0;  // the same after Umeyama alone (of the winning start), mm
  double offsetMm = 0;      // the winning start's arc-length offset o, mm
  bool reversed = false;    // the winning start took the points in reverse order
  int functionEvals = 0;    // LM residual evaluations of the winning start
};

// Registers `points` (>= 3, ordered along the instrument, either direction)
// to `curve` (>= 2 vertices) by minimising sum_i dist(T p_i, curve)^2.
CurveRegistration registerPointsToCurve(const Points3& points, const Points3& curve,
                                        const CurveRegistrationOptions& options = {});

// Dubuisson and Jain's modified Hausdorff distance with the dissertation's
// modification (Section 1.5.2): the distance of each vertex of one polyline
// to the closest point of the other polyline (not its closest vertex),
// averaged per direction; the MHD is the larger mean.
struct HausdorffDistances {
  std::vector<double> aToB;  // (|a|) each vertex of a to polyline b, mm
  std::vector<double> bToA;  // (|b|) each vertex of b to polyline a, mm
  double meanAToB = 0;       // mm
  double meanBToA = 0;       // mm
  double modified = 0;       // max(meanAToB, meanBToA): MHD, mm
  double classic = 0;        // max of all distances: the (polygon) Hausdorff distance, mm
};
HausdorffDistances modifiedHausdorff(const Points3& a, const Points3& b);

struct PlaneFit {
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();  // mm
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();   // unit
  double rmsMm = 0;                                    // rms distance of the points to the plane
  double maxMm = 0;                                    // max distance to the plane
};
// Least-squares plane of >= 3 points (smallest principal axis), as Appendix A.1 measures.
PlaneFit fitPlane(const Points3& points);

}  // namespace endoguide
