#include "model/geometry/surface_from_sdf.h"

#include <sys/mman.h>
#include <vtkCellArray.h>
#include <vtkFloatArray.h>
#include <vtkFlyingEdges3D.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkObjectFactory.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>

#include <algorithm>
#include <cstring>
#include <memory>
#include <new>
#include <unordered_map>

#include "model/base/parallel_tasks.h"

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

// Flying edges on the voxel layers [k0, k1] of the grid (cells k0 .. k1 - 1):
// its vertices and triangles (numbered within the slab).
struct Slab {
  std::vector<Eigen::Vector3f> points;
  std::vector<Eigen::Vector3i> triangles;
};

// Memory mapped for the slabs' dense copies and unmapped after: a freed
// malloc block of this size would raise glibc's mmap threshold, and the next
// ones would stay in the threads' heaps (tens of MB of RSS after the surface).
class PageBuffer {
 public:
  explicit PageBuffer(std::size_t floats) : bytes_(std::max<std::size_t>(1, floats) * 4) {
    void* p = ::mmap(nullptr, bytes_, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (p == MAP_FAILED) throw std::bad_alloc();
    data_ = static_cast<float*>(p);
  }
  ~PageBuffer() { ::munmap(data_, bytes_); }
  PageBuffer(const PageBuffer&) = delete;
  PageBuffer& operator=(const PageBuffer&) = delete;
  float* data() const { return data_; }

 private:
  std::size_t bytes_;
  float* data_ = nullptr;
};

Slab contourSlab(const SdfGrid& sdf, int k0, int k1, float* buffer) {
  const Eigen::Vector3i size(sdf.dims.x(), sdf.dims.y(), k1 - k0 + 1);
  const auto floats = std::size_t(size.cast<std::int64_t>().prod());
  sdf.readBox(Eigen::Vector3i(0, 0, k0), size, buffer);
  vtkNew<vtkImageData> image;
  image->SetExtent(0, size.x() - 1, 0, size.y() - 1, k0, k1);
  image->SetOrigin(sdf.origin.data());
  image->SetSpacing(sdf.spacing, sdf.spacing, sdf.spacing);
  vtkNew<vtkFloatArray> scalars;
  // Zero-copy view of the slab (save = 1: VTK must not free it).
  scalars->SetArray(buffer, vtkIdType(floats), 1);
  image->GetPointData()->SetScalars(scalars);

  vtkNew<vtkFlyingEdges3D> contour;
  contour->SetInputData(image);
  contour->SetValue(0, 0.0);
  contour->ComputeNormalsOff();  // gradients point out of the lumen; we recompute below
  contour->ComputeGradientsOff();
  contour->ComputeScalarsOff();
  contour->Update();
  vtkPolyData* poly = contour->GetOutput();

  Slab out;
  const vtkIdType np = poly->GetNumberOfPoints();
  out.points.resize(static_cast<std::size_t>(np));
  for (vtkIdType i = 0; i < np; ++i) {
    double p[3];
    poly->GetPoint(i, p);
    out.points[std::size_t(i)] = Eigen::Vector3f(float(p[0]), float(p[1]), float(p[2]));
  }
  vtkCellArray* polys = poly->GetPolys();
  vtkIdType n;
  const vtkIdType* ids;
  for (polys->InitTraversal(); polys->GetNextCell(n, ids);)
    if (n == 3) out.triangles.emplace_back(int(ids[0]), int(ids[1]), int(ids[2]));
  return out;
}

// A slab's vertices and triangles appended to `mesh`. The plane k0 is
// shared with the slab before: a vertex near it is that slab's vertex of the
// same position, bit for bit, if it has one (`below`, filled by that slab);
// the vertices near plane k1 are listed in `above` for the next one.
void appendSlab(const SdfGrid& sdf, int k0, int k1, const Slab& slab, TriangleMesh& mesh,
                std::unordered_multimap<PlaneKey, int, PlaneKeyHash>& below,
                std::unordered_multimap<PlaneKey, int, PlaneKeyHash>& above) {
  std::vector<int> id(slab.points.size());
  const double zLo = sdf.origin.z() + sdf.spacing * (k0 + 0.5);
  const double zHi = sdf.origin.z() + sdf.spacing * (k1 - 0.5);
  std::unordered_map<PlaneKey, int, PlaneKeyHash> usedBelow;  // matches taken per position
  for (std::size_t i = 0; i < slab.points.size(); ++i) {
    const Eigen::Vector3f& v = slab.points[i];
    int& out = id[i];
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
  for (const Eigen::Vector3i& t : slab.triangles)
    mesh.triangles.emplace_back(id[std::size_t(t[0])], id[std::size_t(t[1])],
                                id[std::size_t(t[2])]);
}

}  // namespace

TriangleMesh surfaceFromSdf(const SdfGrid& sdf, int slabCells) {
  TriangleMesh mesh;
  if (sdf.empty() || (sdf.dims.array() < 2).any()) return mesh;
  slabCells = std::max(1, slabCells);
  const int slabs = (sdf.dims.z() - 1 + slabCells - 1) / slabCells;
  // The slabs' flying edges in waves of one slab a thread (a dense copy of
  // its layers each), appended in slab order: the mesh does not depend on
  // the thread count.
  const int wave = std::max(1, workerCount(0));
  std::vector<Slab> done(static_cast<std::size_t>(wave));
  std::vector<std::unique_ptr<PageBuffer>> buffers(static_cast<std::size_t>(wave));
  const std::size_t slabFloats =
      std::size_t(sdf.dims.x()) * std::size_t(sdf.dims.y()) * std::size_t(slabCells + 1);
  std::unordered_multimap<PlaneKey, int, PlaneKeyHash> below, above;
  // VTK makes its object factory registry on the first New() of the process,
  // not thread-safely (vtkObjectFactory::Init): two slabs' first images at
  // once made two, one leaked (LeakSanitizer, 1 run in ~6). Made here first.
  vtkObjectFactory::GetRegisteredFactories();
  for (int first = 0; first < slabs; first += wave) {
    const int count = std::min(wave, slabs - first);
    parallelTasks(count, 0, [&](int t, int) {
      const int k0 = (first + t) * slabCells;
      auto& buffer = buffers[std::size_t(t)];  // slot t: one task at a time
      if (!buffer) buffer = std::make_unique<PageBuffer>(slabFloats);
      done[std::size_t(t)] =
          contourSlab(sdf, k0, std::min(sdf.dims.z() - 1, k0 + slabCells), buffer->data());
    });
    for (int t = 0; t < count; ++t) {
      const int k0 = (first + t) * slabCells;
      above.clear();
      appendSlab(sdf, k0, std::min(sdf.dims.z() - 1, k0 + slabCells), done[std::size_t(t)], mesh,
                 below, above);
      done[std::size_t(t)] = Slab();
      std::swap(below, above);
    }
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
