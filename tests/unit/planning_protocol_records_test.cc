// The records the sheet and protocol.json carry from the CT header (issue
// 14): a DICOM series GDCM wrote with patient, study, date, slice thickness
// and contrast prints them; a NIfTI has none ("not in the header"); --patient
// overrides the header's patient.
#include <gtest/gtest.h>

#include "model/ct/ct_dicom_write.h"
#include "model/ct/ct_io.h"
#include "planning/protocol_output.h"
#include "tests/unit/model_ct_util.h"
#include "tests/unit/model_test_util.h"

namespace endoguide {
namespace {

bool has(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

TEST(ProtocolRecords, DicomHeaderRecordsReachTheSheetAndJson) {
  CtVolume ct = testing::smallVolume({12, 10, 9}, Eigen::Matrix3d::Identity());
  ct.metadata.patientId = "EG-0042";
  ct.metadata.studyId = "S17";
  ct.metadata.studyDate = "2026-12-01";
  ct.metadata.sliceThicknessMm = 1.25;
  ct.metadata.contrast = "Iohexol 350";
  testing::TempDir dir;
  const std::string series = (dir.path / "s").string();
  writeDicomSeries(ct, series);
  Protocol p;
  p.ct = readCtMetadata(series);
  const std::string line = protocolSheet(p).records;
  for (const char* part : {"EG-0042", "S17", "2026-12-01", "1.25 mm", "Iohexol 350"})
    EXPECT_TRUE(has(line, part)) << part << " not in " << line;
  EXPECT_FALSE(has(line, "not in the header")) << line;
  const nlohmann::json r = protocolJson({p})["records"];
  EXPECT_EQ(r["patient"], "EG-0042");
  EXPECT_EQ(r["patient_from"], "CT header");
  EXPECT_EQ(r["ct"]["study_id"], "S17");
  EXPECT_EQ(r["ct"]["study_date"], "2026-12-01");
  EXPECT_DOUBLE_EQ(r["ct"]["slice_thickness_mm"].get<double>(), 1.25);
  EXPECT_EQ(r["ct"]["contrast"], "Iohexol 350");
  // --patient wins over the header.
  p.patient = "Doe^Jane";
  EXPECT_TRUE(has(protocolSheet(p).records, "Doe^Jane"));
  EXPECT_FALSE(has(protocolSheet(p).records, "EG-0042"));
  EXPECT_EQ(protocolJson({p})["records"]["patient_from"], "--patient");
  EXPECT_EQ(protocolJson({p})["records"]["ct"]["patient_id"], "EG-0042");  // still recorded
}

TEST(ProtocolRecords, NiftiRecordsAreNotInTheHeader) {
  const CtVolume ct = testing::smallVolume({12, 10, 9}, Eigen::Matrix3d::Identity());
  testing::TempDir dir;
  const std::string file = (dir.path / "ct.nii.gz").string();
  writeNifti(ct, file);
  Protocol p;
  p.ct = readCtMetadata(file);
  const std::string line = protocolSheet(p).records;
  // Patient, study, date, thickness and contrast: five times "not in the header".
  int count = 0;
  for (std::size_t at = 0; (at = line.find("not in the header", at)) != std::string::npos; ++at)
    ++count;
  EXPECT_EQ(count, 5) << line;
  const nlohmann::json c = protocolJson({p})["records"]["ct"];
  EXPECT_EQ(c["format"], "NIfTI");
  for (const char* k : {"patient_id", "study_id", "study_date", "slice_thickness_mm", "contrast"})
    EXPECT_TRUE(c[k].is_null()) << k;
  // No CT at all: blanks to fill in, no CT fields.
  Protocol none;
  EXPECT_FALSE(has(protocolSheet(none).records, "not in the header"));
  EXPECT_TRUE(protocolJson({none})["records"]["ct"].is_null());
}

}  // namespace
}  // namespace endoguide
