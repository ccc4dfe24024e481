#include "model/instrument/instrument_vtp.h"

#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkDoubleArray.h>
#include <vtkIntArray.h>
#include <vtkNew.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkXMLPolyDataWriter.h>

#include "model/base/atomic_file.h"
#include "model/base/error.h"

namespace endoguide {

void writeShapesVtp(const std::vector<InstrumentShape>& shapes, const std::string& path) {
  vtkNew<vtkPoints> points;
  vtkNew<vtkCellArray> lines;
  vtkNew<vtkIntArray> shapeIndex, linkIndex, part;
  vtkNew<vtkDoubleArray> diameter, energy;
  shapeIndex->SetName("shape");
  linkIndex->SetName("link");
  part->SetName("part");
  diameter->SetName("diameter_mm");
  energy->SetName("energy");
  for (std::size_t s = 0; s < shapes.size(); ++s) {
    const InstrumentShape& shape = shapes[s];
    for (int i = 0; i < shape.links(); ++i) {
      const Eigen::Vector3d a = shape.worldFromLink[i].translation();
      const Eigen::Vector3d b = shape.worldFromLink[i] * Eigen::Vector3d(0, 0, shape.length[i]);
      lines->InsertNextCell(2);
      lines->InsertCellPoint(points->InsertNextPoint(a.data()));
      lines->InsertCellPoint(points->InsertNextPoint(b.data()));
      shapeIndex->InsertNextValue(int(s));
      linkIndex->InsertNextValue(i);
      part->InsertNextValue(int(shape.part[i]));
      diameter->InsertNextValue(shape.diameter[i]);
      energy->InsertNextValue(shape.energy);
    }
  }
  vtkNew<vtkPolyData> poly;
  poly->SetPoints(points);
  poly->SetLines(lines);
  for (vtkDataArray* a :
       std::initializer_list<vtkDataArray*>{shapeIndex, linkIndex, part, diameter, energy})
    poly->GetCellData()->AddArray(a);
  writeAtomically(path, [&](const std::filesystem::path& tmp) {
    vtkNew<vtkXMLPolyDataWriter> writer;
    writer->SetFileName(tmp.c_str());
    writer->SetInputData(poly);
    if (writer->Write() != 1) throw inputError(path, 0, "cannot write VTP file");
  });
}

}  // namespace endoguide
