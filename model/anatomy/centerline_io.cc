#include "model/anatomy/centerline_io.h"

#include <vtkCellArray.h>
#include <vtkDoubleArray.h>
#include <vtkIntArray.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkXMLPolyDataWriter.h>

#include <cstdio>
#include <filesystem>
#include <numeric>

#include "model/base/atomic_file.h"
#include "model/base/error.h"

namespace endoguide {

namespace {

std::string csvText(const CenterlineGraph& graph) {
  std::string text = "id,parent,radius_mm,x1,y1,z1,x2,y2,z2\n";
  char row[256];
  for (const Branch& b : graph.branches) {
    const double r = std::accumulate(b.radii.begin(), b.radii.end(), 0.0) / double(b.radii.size());
    const Eigen::Vector3d& p = b.points.front();
    const Eigen::Vector3d& q = b.points.back();
    std::snprintf(row, sizeof row, "%d,%d,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f\n", b.id,
                  b.parent < 0 ? -1 : graph.branches[b.parent].id, r, p.x(), p.y(), p.z(), q.x(),
                  q.y(), q.z());
    text += row;
  }
  return text;
}

void writeVtp(const CenterlineGraph& graph, const std::string& path) {
  vtkNew<vtkPoints> points;
  vtkNew<vtkCellArray> lines;
  vtkNew<vtkDoubleArray> radius;
  radius->SetName("radius_mm");
  vtkNew<vtkIntArray> branchId;
  branchId->SetName("branch");
  for (const Branch& b : graph.branches) {
    lines->InsertNextCell(vtkIdType(b.points.size()));
    for (std::size_t i = 0; i < b.points.size(); ++i) {
      lines->InsertCellPoint(points->InsertNextPoint(b.points[i].data()));
      radius->InsertNextValue(b.radii[i]);
      branchId->InsertNextValue(b.id);
    }
  }
  vtkNew<vtkPolyData> poly;
  poly->SetPoints(points);
  poly->SetLines(lines);
  poly->GetPointData()->AddArray(radius);
  poly->GetPointData()->AddArray(branchId);
  writeAtomically(path, [&](const std::filesystem::path& tmp) {
    vtkNew<vtkXMLPolyDataWriter> writer;
    writer->SetFileName(tmp.c_str());
    writer->SetInputData(poly);
    if (writer->Write() != 1) throw inputError(path, 0, "cannot write VTP file");
  });
}

}  // namespace

void writeCenterline(const CenterlineGraph& graph, const std::string& path) {
  const std::string ext = std::filesystem::path(path).extension().string();
  if (ext == ".csv") return writeTextAtomically(path, csvText(graph));
  if (ext == ".vtp") return writeVtp(graph, path);
  throw inputError(path, 0, "option '--centerline': unknown format (use .csv or .vtp)");
}

}  // namespace endoguide
