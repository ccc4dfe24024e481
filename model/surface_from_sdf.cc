#include "model/surface_from_sdf.h"

#include <vtkFlyingEdges3D.h>
#include <vtkFloatArray.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>
#include <vtkCellArray.h>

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
  // Flying edges winds triangles so their normals follow the field's gradient,
  // which points out of the lumen (sdf grows outward); check on one vertex.
  if (!mesh.vertices.empty()) {
    const Eigen::Vector3d p = mesh.vertices[0].cast<double>();
    if (sdf.gradient(p).dot(mesh.normals[0].cast<double>()) < 0) {
      for (auto& t : mesh.triangles) std::swap(t[1], t[2]);
      for (auto& nn : mesh.normals) nn = -nn;
    }
  }
  return mesh;
}

}  // namespace endoguide
