#include "model/ct/ct_airway.h"

#include <vtkCellArray.h>
#include <vtkNew.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkQuadricDecimation.h>
#include <vtkTriangleFilter.h>
#include <vtkWindowedSincPolyDataFilter.h>

#include <chrono>

#include "model/anatomy/lumen_centerline.h"
#include "model/base/error.h"
#include "model/ct/ct_distance.h"
#include "model/ct/ct_io.h"
#include "model/geometry/surface_from_sdf.h"

namespace endoguide {

namespace {

double msSince(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t).count();
}

vtkNew<vtkPolyData> toPolyData(const TriangleMesh& mesh) {
  vtkNew<vtkPoints> points;
  points->SetDataTypeToFloat();
  points->SetNumberOfPoints(vtkIdType(mesh.vertices.size()));
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i)
    points->SetPoint(vtkIdType(i), mesh.vertices[i].data());
  vtkNew<vtkCellArray> polys;
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const vtkIdType ids[3] = {t[0], t[1], t[2]};
    polys->InsertNextCell(3, ids);
  }
  vtkNew<vtkPolyData> poly;
  poly->SetPoints(points);
  poly->SetPolys(polys);
  return poly;
}

TriangleMesh fromPolyData(vtkPolyData* poly) {
  TriangleMesh mesh;
  mesh.vertices.resize(std::size_t(poly->GetNumberOfPoints()));
  for (vtkIdType i = 0; i < poly->GetNumberOfPoints(); ++i) {
    double p[3];
    poly->GetPoint(i, p);
    mesh.vertices[std::size_t(i)] = Eigen::Vector3d(p[0], p[1], p[2]).cast<float>();
  }
  vtkIdType n;
  const vtkIdType* ids;
  vtkCellArray* polys = poly->GetPolys();
  for (polys->InitTraversal(); polys->GetNextCell(n, ids);)
    if (n == 3) mesh.triangles.emplace_back(int(ids[0]), int(ids[1]), int(ids[2]));
  computeVertexNormals(mesh);
  return mesh;
}

// The reference point r: the centre of the lumen's top layer (the trachea
// leaves a chest CT at its top), so no stub of lumen lies above it for the
// centerline to take for a branch.
Eigen::Vector3d tracheaEntry(const SdfGrid& sdf, const Eigen::Vector3d& seed) {
  double top = -1e30;
  for (int k = 0; k < sdf.dims.z(); ++k)
    for (int j = 0; j < sdf.dims.y(); ++j)
      for (int i = 0; i < sdf.dims.x(); ++i)
        if (sdf.at(i, j, k) < 0) top = std::max(top, sdf.voxelCenter(i, j, k).z());
  const double z0 = top - std::max(1.0, sdf.spacing), z1 = top;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  double weight = 0;
  for (int k = 0; k < sdf.dims.z(); ++k) {
    const double z = sdf.voxelCenter(0, 0, k).z();
    if (z < z0 || z > z1) continue;
    for (int j = 0; j < sdf.dims.y(); ++j)
      for (int i = 0; i < sdf.dims.x(); ++i)
        if (sdf.at(i, j, k) < 0) sum += sdf.voxelCenter(i, j, k), weight += 1;
  }
  const Eigen::Vector3d entry = weight > 0 ? Eigen::Vector3d(sum / weight) : seed;
  return sdf.value(entry) < 0 ? entry : seed;
}

}  // namespace

TriangleMesh smoothAndDecimate(const TriangleMesh& mesh, int iterations, double reduction) {
  if (mesh.empty()) return mesh;
  vtkNew<vtkPolyData> poly = toPolyData(mesh);
  vtkSmartPointer<vtkPolyData> current = poly.Get();
  vtkNew<vtkWindowedSincPolyDataFilter> smoother;
  if (iterations > 0) {
    smoother->SetInputData(current);
    smoother->SetNumberOfIterations(iterations);
    smoother->SetPassBand(0.1);
    smoother->BoundarySmoothingOff();
    smoother->FeatureEdgeSmoothingOff();
    smoother->NonManifoldSmoothingOn();
    smoother->NormalizeCoordinatesOn();
    smoother->Update();
    current = smoother->GetOutput();
  }
  vtkNew<vtkQuadricDecimation> decimate;
  if (reduction > 0) {
    decimate->SetInputData(current);
    decimate->SetTargetReduction(std::min(reduction, 0.99));
    decimate->VolumePreservationOn();
    decimate->Update();
    current = decimate->GetOutput();
  }
  return fromPolyData(current);
}

CtAirway airwayFromCt(const CtVolume& ct, const CtAirwayOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  CtAirway out;
  out.seedFound = !o.seed;
  out.seed = o.seed ? *o.seed : findTracheaSeed(ct);
  AirwaySegmentation seg = segmentAirway(ct, out.seed, o.segmentation);
  out.thresholdHu = seg.thresholdHu;
  out.leakStopped = seg.leakStopped;
  out.voxels = seg.voxels;
  out.segmentMs = msSince(start);

  auto t = std::chrono::steady_clock::now();
  const VoxelSdf voxelSdf = maskDistance(seg.mask, ct, seg.lo, seg.hi, o.airway.band, o.smoothSdf);
  seg.mask = {};
  const double spacing = o.airway.sdfSpacing > 0 ? o.airway.sdfSpacing : ct.spacing.minCoeff();
  const Eigen::Vector3d extent = (voxelSdf.dims.cast<double>().cwiseProduct(ct.spacing));
  double budgetBytes = 0;  // every brick (no estimate for a CT's lumen)
  SdfGrid sdf = resampleToWorld(voxelSdf, ct,
                                chooseSpacing(extent, o.airway.sdfSpacing, spacing,
                                              o.airway.maxVoxels, ct.source, {}, &budgetBytes));
  out.sdfMs = msSince(t);

  t = std::chrono::steady_clock::now();
  const Eigen::Vector3d entry = o.airway.entry ? *o.airway.entry : tracheaEntry(sdf, out.seed);
  CenterlineGraph graph = extractCenterline(sdf, entry);
  out.centerlineMs = msSince(t);
  out.checks = checkAirway(ct, graph);
  if (!out.checks.passed()) throw inputError(ct.source, 0, out.checks.failure);

  // The trachea above the CT's top cut, before the surface is made, so that
  // the surface runs on through the cut to r.
  ProximalExtension proximal;
  if (!o.airway.entry && o.airway.referenceAboveCarinaMm > 0) {
    proximal = planProximalExtension(graph, o.airway.referenceAboveCarinaMm);
    extendSdf(proximal, sdf);
    extendCenterline(proximal, graph);
  }

  t = std::chrono::steady_clock::now();
  TriangleMesh surface;
  if (o.airway.buildSurface) {
    surface = surfaceFromSdf(sdf);
    double reduction = o.decimation;
    const double n = double(surface.triangles.size());
    if (n * (1 - reduction) > double(o.maxTriangles)) reduction = 1 - double(o.maxTriangles) / n;
    surface = smoothAndDecimate(surface, o.smoothIterations, reduction);
  }
  out.surfaceMs = msSince(t);

  AirwayOptions airwayOptions = o.airway;
  airwayOptions.referenceAboveCarinaMm = 0;  // done above
  out.airway =
      finishAirway(std::move(sdf), std::move(graph), std::move(surface), ct.source, airwayOptions);
  out.airway.proximal = proximal;
  out.airway.proximalNote = proximalExtensionNote(proximal, "CT");
  out.airway.sdfBudgetBytes = budgetBytes;  // a cache hit checks the same bytes
  out.airway.buildMs = msSince(start);
  return out;
}

Airway loadCtAnatomy(const std::string& path, const std::optional<Eigen::Vector3d>& seed,
                     const AirwayOptions& options) {
  CtAirwayOptions o;
  o.seed = seed;
  o.airway = options;
  return airwayFromCt(readCtVolume(path), o).airway;
}

}  // namespace endoguide
