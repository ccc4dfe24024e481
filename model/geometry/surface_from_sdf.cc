#include "model/geometry/surface_from_sdf.h"

#include <vtkCellArray.h>
#include <vtkFloatArray.h>
#include <vtkFlyingEdges3D.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>

#include <algorithm>

namespace endoguide {

TriangleMesh surfaceFromSdf(const SdfGrid& sdf) {
  vtkNew<vtkImageData> image;
  image->SetDimensions(sdf.dims.x(), sdf.dims.y(), sdf.dims.z());
  image->SetOrigin(sdf.origin.data());
  image->SetSpacing(sdf.spacing, sdf.spacing, sdf.spacing);
  vtkNew<vtkFloatArray> scalars;
  // Zero-copy view of the grid (save = 1: VTK must not free it).
  scalars->SetArray(const_cast<float*>(sdf.values.data()), vtkIdType(sdf.values.size()), 1);
  image->GetPointData()->SetScalars(scalars);

  vtkNew<vtkFlyingEdges3D> contour;
  contour->SetInputData(image);
  contour->SetValue(0, 0.0);
  contour->ComputeNormalsOff();  // gradients point out of the lumen; we recompute below
  contour->ComputeGradientsOff();
  contour->ComputeScalarsOff();
  contour->Update();
  vtkPolyData* poly = contour->GetOutput();

  TriangleMesh mesh;
  mesh.vertices.resize(poly->GetNumberOfPoints());
  for (vtkIdType i = 0; i < poly->GetNumberOfPoints(); ++i) {
    double p[3];
    poly->GetPoint(i, p);
    mesh.vertices[i] = Eigen::Vector3f(float(p[0]), float(p[1]), float(p[2]));
  }
  vtkCellArray* polys = poly->GetPolys();
  mesh.triangles.reserve(polys->GetNumberOfCells());
  vtkIdType n;
  const vtkIdType* ids;
  for (polys->InitTraversal(); polys->GetNextCell(n, ids);)
    if (n == 3) mesh.triangles.emplace_back(int(ids[0]), int(ids[1]), int(ids[2]));
  computeVertexNormals(mesh);
  // Normals must point out of the lumen, along the SDF's gradient. One
  // vertex can sit where the gradient is unreliable (a ridge, a kink), so
  // a vote over sampled triangles decides.
  long agree = 0, disagree = 0;
  const std::size_t step = std::max<std::size_t>(1, mesh.triangles.size() / 997);
  for (std::size_t t = 0; t < mesh.triangles.size(); t += step) {
    const Eigen::Vector3i& tri = mesh.triangles[t];
    const Eigen::Vector3f a = mesh.vertices[tri[0]], b = mesh.vertices[tri[1]],
                          c = mesh.vertices[tri[2]];
    const Eigen::Vector3d n = (b - a).cross(c - a).cast<double>();
    const double d = sdf.gradient(((a + b + c) / 3).cast<double>()).dot(n);
    if (d > 0) ++agree;
    if (d < 0) ++disagree;
  }
  if (disagree > agree) {
    for (auto& t : mesh.triangles) std::swap(t[1], t[2]);
    for (auto& nn : mesh.normals) nn = -nn;
  }
  return mesh;
}

}  // namespace endoguide
