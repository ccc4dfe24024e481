#include "model/geometry/surface_from_sdf.h"

#include <vtkCellArray.h>
#include <vtkFloatArray.h>
#include <vtkFlyingEdges3D.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>

#include <algorithm>
#include <cstring>
#include <unordered_map>

namespace endoguide {

namespace {

// The bits of a vertex's position.
struct PlaneKey {
  std::uint32_t x, y, z;
  bool operator==(const PlaneKey& o) const { return x == o.x && y == o.y && z == o.z; }
};
struct PlaneKeyHash {
  std::size_t operator()(const PlaneKey& k) const {
    return (std::size_t(k.x) * 0x9E3779B97F4A7C15ull) ^ (std::size_t(k.y) * 0xC2B2AE3D27D4EB4Full) ^
           (std::size_t(k.z) + 0x632BE59BD9B4E019ull);
  }
};
PlaneKey keyOf(const Eigen::Vector3f& v) {
  PlaneKey k;
  std::memcpy(&k.x, &v.x(), 4);
  std::memcpy(&k.y, &v.y(), 4);
  std::memcpy(&k.z, &v.z(), 4);
  return k;
}

// Flying edges on the voxel layers [k0, k1] of the grid (cells k0 .. k1 - 1),
// appended to `mesh`. The plane k0 is shared with the slab before: a vertex
// near it is that slab's vertex of the same position, bit for bit, if it has
// one (`below`, filled by that slab); the vertices near plane k1 are listed
// in `above` for the next one.
void extractSlab(const SdfGrid& sdf, int k0, int k1, std::vector<float>& buffer, TriangleMesh& mesh,
                 std::unordered_multimap<PlaneKey, int, PlaneKeyHash>& below,
                 std::unordered_multimap<PlaneKey, int, PlaneKeyHash>& above) {
  const Eigen::Vector3i size(sdf.dims.x(), sdf.dims.y(), k1 - k0 + 1);
  buffer.resize(std::size_t(size.cast<std::int64_t>().prod()));
  sdf.readBox(Eigen::Vector3i(0, 0, k0), size, buffer.data());
  vtkNew<vtkImageData> image;
  image->SetExtent(0, size.x() - 1, 0, size.y() - 1, k0, k1);
  image->SetOrigin(sdf.origin.data());
  image->SetSpacing(sdf.spacing, sdf.spacing, sdf.spacing);
  vtkNew<vtkFloatArray> scalars;
  // Zero-copy view of the slab (save = 1: VTK must not free it).
  scalars->SetArray(buffer.data(), vtkIdType(buffer.size()), 1);
  image->GetPointData()->SetScalars(scalars);

  vtkNew<vtkFlyingEdges3D> contour;
  contour->SetInputData(image);
  contour->SetValue(0, 0.0);
  contour->ComputeNormalsOff();  // gradients point out of the lumen; we recompute below
  contour->ComputeGradientsOff();
  contour->ComputeScalarsOff();
  contour->Update();
  vtkPolyData* poly = contour->GetOutput();

  const vtkIdType np = poly->GetNumberOfPoints();
  std::vector<int> id(static_cast<std::size_t>(np));
  std::vector<Eigen::Vector3f> points(static_cast<std::size_t>(np));
  for (vtkIdType i = 0; i < np; ++i) {
    double p[3];
    poly->GetPoint(i, p);
    points[std::size_t(i)] = Eigen::Vector3f(float(p[0]), float(p[1]), float(p[2]));
  }
  const double zLo = sdf.origin.z() + sdf.spacing * (k0 + 0.5);
  const double zHi = sdf.origin.z() + sdf.spacing * (k1 - 0.5);
  std::unordered_map<PlaneKey, int, PlaneKeyHash> usedBelow;  // matches taken per position
  for (vtkIdType i = 0; i < np; ++i) {
    const Eigen::Vector3f& v = points[std::size_t(i)];
    int& out = id[std::size_t(i)];
    out = -1;
    if (!below.empty() && v.z() < zLo) {
      const auto range = below.equal_range(keyOf(v));
      int skip = usedBelow[keyOf(v)]++;
      for (auto it = range.first; it != range.second; ++it)
        if (skip-- == 0) out = it->second;
    }
    if (out < 0) {
      out = int(mesh.vertices.size());
      mesh.vertices.push_back(v);
    }
    if (v.z() > zHi) above.emplace(keyOf(v), out);
  }
  vtkCellArray* polys = poly->GetPolys();
  vtkIdType n;
  const vtkIdType* ids;
  for (polys->InitTraversal(); polys->GetNextCell(n, ids);)
    if (n == 3)
      mesh.triangles.emplace_back(id[std::size_t(ids[0])], id[std::size_t(ids[1])],
                                  id[std::size_t(ids[2])]);
}

}  // namespace

TriangleMesh surfaceFromSdf(const SdfGrid& sdf, int slabCells) {
  TriangleMesh mesh;
  if (sdf.empty() || (sdf.dims.array() < 2).any()) return mesh;
  slabCells = std::max(1, slabCells);
  std::vector<float> buffer;
  std::unordered_multimap<PlaneKey, int, PlaneKeyHash> below, above;
  for (int k0 = 0; k0 + 1 < sdf.dims.z(); k0 += slabCells) {
    const int k1 = std::min(sdf.dims.z() - 1, k0 + slabCells);
    above.clear();
    extractSlab(sdf, k0, k1, buffer, mesh, below, above);
    std::swap(below, above);
  }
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
