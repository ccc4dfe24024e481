#include "planning/experiment_validation.h"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <fstream>
#include <sstream>

#include "model/base/atomic_file.h"
#include "model/base/error.h"
#include "model/base/json_fields.h"
#include "planning/plot.h"

namespace endoguide {

namespace {

bool parseNumber(const std::string& field, double& value) {
  std::istringstream in(field);
  in >> value;
  if (in.fail()) return false;
  in >> std::ws;
  return in.eof();
}

// Second-largest spread of the points, mm: ~0 when they lie on one line.
double lateralSpread(const Points3& p) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& q : p) c += q;
  c /= double(p.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& q : p) cov += (q - c) * (q - c).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov / double(p.size()));
  return std::sqrt(std::max(0.0, eig.eigenvalues()(1)));
}

nlohmann::json vec(const Eigen::Vector3d& v) {
  return toJson(v);
}

}  // namespace

Points3 readMarkersCsv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw inputError(path, 0, "cannot read the marker file");
  Points3 markers;
  std::string line;
  int number = 0;
  bool headerAllowed = true;
  while (std::getline(in, line)) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const size_t first = line.find_first_not_of(" \t");
    if (first == std::string::npos || line[first] == '#') continue;
    std::vector<std::string> fields;
    std::stringstream row(line);
    for (std::string f; std::getline(row, f, ',');) fields.push_back(f);
    Eigen::Vector3d p;
    bool numeric = fields.size() == 3;
    for (int i = 0; numeric && i < 3; ++i) numeric = parseNumber(fields[i], p[i]);
    if (!numeric && headerAllowed && fields.size() == 3 && !parseNumber(fields[0], p[0])) {
      headerAllowed = false;  // "x,y,z" or "x_mm,y_mm,z_mm"
      continue;
    }
    if (fields.size() != 3)
      throw inputError(path, number,
                       "expected 3 fields x,y,z (mm), got " + std::to_string(fields.size()));
    if (!numeric || !p.allFinite())
      throw inputError(path, number, "expected numbers x,y,z (mm): '" + line + "'");
    headerAllowed = false;
    markers.push_back(p);
  }
  if (markers.size() < 3)
    throw inputError(path, 0, "needs at least 3 markers, has " + std::to_string(markers.size()));
  if (lateralSpread(markers) < 1e-6)
    throw inputError(path, 0, "the markers lie on one line: the rotation about it is undetermined");
  return markers;
}

SimulatedShapes readSimulatedShapes(const std::string& path) {
  const nlohmann::json root = readJsonFile(path);
  if (!root.is_object()) throw inputError(path, 0, "expected a JSON object (simulate's output)");
  const JsonFields top(root, path, "");
  SimulatedShapes s;
  s.depthMm = top.number("depth_mm", 0);
  s.endoscope = top.string("endoscope", "");
  const nlohmann::json& shapes = top.raw("shapes");
  if (!shapes.is_array()) top.fail("shapes", "expected an array");
  if (shapes.empty())
    throw InfeasibleError(path + ": no shape to validate (the simulation was stuck)");
  for (size_t i = 0; i < shapes.size(); ++i) {
    const std::string at = "shapes[" + std::to_string(i) + "]";
    if (!shapes[i].is_object()) throw inputError(path, 0, "field '" + at + "': expected an object");
    const JsonFields shape(shapes[i], path, at);
    const nlohmann::json& links = shape.raw("links");
    if (!links.is_array() || links.empty()) shape.fail("links", "expected a non-empty array");
    Points3 curve;
    Eigen::Vector3d tip;
    for (size_t j = 0; j < links.size(); ++j) {
      const std::string lat = at + ".links[" + std::to_string(j) + "]";
      if (!links[j].is_object())
        throw inputError(path, 0, "field '" + lat + "': expected an object");
      const JsonFields link(links[j], path, lat);
      const Eigen::Vector3d origin = link.vector3("origin_mm");
      const Eigen::Vector3d z = link.vector3("z_axis");
      const double length = link.positive("length_mm", -1);
      if (length <= 0) link.fail("length_mm", "missing");
      if (std::abs(z.norm() - 1) > 1e-6) link.fail("z_axis", "expected a unit vector");
      curve.push_back(origin);
      tip = origin + length * z;
    }
    curve.push_back(tip);
    s.curves.push_back(std::move(curve));
    s.energies.push_back(shape.number("energy", 0));
  }
  return s;
}

ValidationResult validateShapes(const SimulatedShapes& shapes, const Points3& markers, int only) {
  ValidationResult r;
  r.markerPlane = fitPlane(markers);
  for (int i = 0; i < int(shapes.curves.size()); ++i) {
    if (only >= 0 && i != only) continue;
    const Points3& curve = shapes.curves[i];
    ShapeValidation v;
    v.shape = i;
    v.registration = registerPointsToCurve(markers, curve);
    v.coveredFromMm = INFINITY;
    v.coveredToMm = -INFINITY;
    for (const Eigen::Vector3d& m : markers) {
      v.registered.push_back(v.registration.curveFromPoints * m);
      v.closest.push_back(closestPointOnPolyline(curve, v.registered.back()));
      v.coveredFromMm = std::min(v.coveredFromMm, v.closest.back().arcLengthMm);
      v.coveredToMm = std::max(v.coveredToMm, v.closest.back().arcLengthMm);
    }
    v.mhd = modifiedHausdorff(v.registered, subPolyline(curve, v.coveredFromMm, v.coveredToMm));
    r.shapes.push_back(std::move(v));
  }
  for (int i = 1; i < int(r.shapes.size()); ++i)
    if (r.shapes[i].mhd.modified < r.shapes[r.best].mhd.modified) r.best = i;
  return r;
}

nlohmann::json validationJson(const ValidationResult& r, const SimulatedShapes& shapes,
                              const Points3& markers, const std::string& shapesFile,
                              const std::string& markersFile) {
  const ShapeValidation& best = r.shapes[r.best];
  nlohmann::json perShape = nlohmann::json::array();
  for (const ShapeValidation& v : r.shapes)
    perShape.push_back({{"shape", v.shape},
                        {"energy", shapes.energies[v.shape]},
                        {"mhd_mm", v.mhd.modified},
                        {"mean_markers_to_shape_mm", v.mhd.meanAToB},
                        {"mean_shape_to_markers_mm", v.mhd.meanBToA},
                        {"hausdorff_mm", v.mhd.classic},
                        {"rms_mm", v.registration.rmsMm},
                        {"initial_rms_mm", v.registration.initialRmsMm},
                        {"covered_from_mm", v.coveredFromMm},
                        {"covered_to_mm", v.coveredToMm}});
  const Eigen::Isometry3d& t = best.registration.curveFromPoints;
  const Eigen::AngleAxisd aa(t.linear());
  nlohmann::json matrix = nlohmann::json::array();
  for (int row = 0; row < 4; ++row) {
    nlohmann::json values = nlohmann::json::array();
    for (int col = 0; col < 4; ++col) values.push_back(t.matrix()(row, col));
    matrix.push_back(values);
  }
  nlohmann::json perMarker = nlohmann::json::array();
  for (size_t i = 0; i < markers.size(); ++i)
    perMarker.push_back({{"index", i},
                         {"measured_mm", vec(markers[i])},
                         {"registered_mm", vec(best.registered[i])},
                         {"closest_on_shape_mm", vec(best.closest[i].point)},
                         {"arc_length_mm", best.closest[i].arcLengthMm},
                         {"distance_mm", best.closest[i].distanceMm}});
  return {{"shapes_file", shapesFile},
          {"markers_file", markersFile},
          {"endoscope", shapes.endoscope},
          {"depth_mm", shapes.depthMm},
          {"marker_count", markers.size()},
          {"best_shape", best.shape},
          {"mhd_mm", best.mhd.modified},
          {"hausdorff_mm", best.mhd.classic},
          {"rms_mm", best.registration.rmsMm},
          {"transform",
           {{"maps", "marker frame -> shape (world) frame"},
            {"matrix", matrix},
            {"translation_mm", vec(t.translation())},
            {"rotation_axis", vec(aa.axis())},
            {"rotation_deg", aa.angle() * 180 / M_PI},
            {"markers_reversed", best.registration.reversed},
            {"initial_offset_mm", best.registration.offsetMm},
            {"lm_function_evals", best.registration.functionEvals}}},
          {"marker_plane",
           {{"rms_mm", r.markerPlane.rmsMm},
            {"max_mm", r.markerPlane.maxMm},
            {"normal", vec(r.markerPlane.normal)}}},
          {"shapes", perShape},
          {"markers", perMarker}};
}

namespace {

// Two views of the best shape with the registered markers: in its own plane and edge-on.
PlotFigure validationFigure(const ValidationResult& r, const SimulatedShapes& shapes) {
  const ShapeValidation& best = r.shapes[r.best];
  const Points3& curve = shapes.curves[best.shape];
  const PlaneFit plane = fitPlane(curve.size() >= 3 ? curve : best.registered);
  Eigen::Vector3d e1 = curve.back() - curve.front();
  e1 -= e1.dot(plane.normal) * plane.normal;
  e1 = e1.norm() > 1e-9 ? e1.normalized() : plane.normal.unitOrthogonal();
  const Eigen::Vector3d e2 = plane.normal.cross(e1);
  PlotFigure f;
  f.widthPx = 1200;
  f.heightPx = 620;
  char title[160];
  std::snprintf(title, sizeof title, "Model validation: shape %d of %zu, MHD %.2f mm, %zu markers",
                best.shape, shapes.curves.size(), best.mhd.modified, best.registered.size());
  f.title = title;
  const Eigen::Vector3d axes[2][2] = {{e1, e2}, {e1, plane.normal}};
  const char* names[2] = {"in the shape's plane", "edge-on (out of plane)"};
  for (int view = 0; view < 2; ++view) {
    PlotPanel p;
    p.title = names[view];
    p.xLabel = "u (mm)";
    p.yLabel = view == 0 ? "v (mm)" : "w (mm)";
    p.equalAspect = view == 0;
    auto project = [&](const Eigen::Vector3d& q) {
      return Eigen::Vector2d((q - plane.centroid).dot(axes[view][0]),
                             (q - plane.centroid).dot(axes[view][1]));
    };
    for (int i = 0; i < int(shapes.curves.size()); ++i) {
      if (i == best.shape) continue;
      PlotSeries other = plotSeries(i == (best.shape == 0 ? 1 : 0) ? "other shapes" : "",
                                    PlotStyle::Line, {0.7, 0.7, 0.7, 1}, 1.0);
      for (const Eigen::Vector3d& q : shapes.curves[i]) other.xy.push_back(project(q));
      p.series.push_back(other);
    }
    PlotSeries model = plotSeries("model (joints)", PlotStyle::LinePoints, plotColour(0), 2.0);
    for (const Eigen::Vector3d& q : curve) model.xy.push_back(project(q));
    PlotSeries gaps = plotSeries("", PlotStyle::Segments, {0.2, 0.2, 0.2, 1}, 1.0);
    PlotSeries measured = plotSeries("markers (registered)", PlotStyle::Points, plotColour(1), 9.0);
    for (size_t i = 0; i < best.registered.size(); ++i) {
      measured.xy.push_back(project(best.registered[i]));
      gaps.xy.push_back(project(best.registered[i]));
      gaps.xy.push_back(project(best.closest[i].point));
    }
    p.series.push_back(model);
    p.series.push_back(gaps);
    p.series.push_back(measured);
    if (view == 0) {
      char line[120];
      std::snprintf(line, sizeof line, "rms %.2f mm, Hausdorff %.2f mm", best.registration.rmsMm,
                    best.mhd.classic);
      p.notes.push_back(line);
      std::snprintf(line, sizeof line, "markers cover %.0f-%.0f mm of %.0f mm", best.coveredFromMm,
                    best.coveredToMm, arcLengths(curve).back());
      p.notes.push_back(line);
    }
    f.panels.push_back(p);
  }
  return f;
}

std::string markersCsv(const ShapeValidation& best, const Points3& markers) {
  std::string out =
      "index,x_mm,y_mm,z_mm,registered_x_mm,registered_y_mm,registered_z_mm,"
      "arc_length_mm,distance_mm\n";
  char row[320];
  for (size_t i = 0; i < markers.size(); ++i) {
    const Eigen::Vector3d& m = markers[i];
    const Eigen::Vector3d& q = best.registered[i];
    std::snprintf(row, sizeof row, "%zu,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.3f,%.4f\n", i, m.x(), m.y(),
                  m.z(), q.x(), q.y(), q.z(), best.closest[i].arcLengthMm,
                  best.closest[i].distanceMm);
    out += row;
  }
  return out;
}

}  // namespace

std::vector<std::filesystem::path> writeValidationOutputs(const ValidationResult& r,
                                                          const SimulatedShapes& shapes,
                                                          const Points3& markers,
                                                          const nlohmann::json& json,
                                                          const std::filesystem::path& dir) {
  makeOutputDirectories(dir);
  const PlotFigure figure = validationFigure(r, shapes);
  const std::vector<std::filesystem::path> paths = {dir / "validation.json", dir / "markers.csv",
                                                    dir / "validation.png", dir / "validation.svg"};
  writeTextAtomically(paths[0], json.dump(1) + "\n");
  writeTextAtomically(paths[1], markersCsv(r.shapes[r.best], markers));
  writePlotPng(figure, paths[2].string());
  writePlotSvg(figure, paths[3].string());
  return paths;
}

}  // namespace endoguide
