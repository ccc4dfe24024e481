// DICOM as it comes (issue 10): series written by GDCM itself the ways PACS
// exports come (compressed, UID blanked, any names, nested, with a scout, a
// dose report and a DICOMDIR, multi-frame, tilted, uneven) read back to the
// voxels they were written from.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <fstream>

#include "model/base/error.h"
#include "model/base/resource_limits.h"
#include "model/ct/ct_dicom.h"
#include "model/ct/ct_dicom_write.h"
#include "model/ct/ct_io.h"
#include "tests/unit/model_ct_util.h"
#include "tests/unit/model_test_util.h"

namespace endoguide {
namespace {

namespace fs = std::filesystem;
using testing::smallVolume;
using testing::TempDir;

Eigen::Matrix3d oblique() {
  return (Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

void expectInputError(const std::string& path, const std::string& fragment) {
  try {
    readCtVolume(path);
    FAIL() << "no error for " << path;
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

void expectSameVolume(const CtVolume& a, const CtVolume& b) {
  ASSERT_EQ(a.dims, b.dims);
  EXPECT_TRUE(a.spacing.isApprox(b.spacing, 1e-5)) << b.spacing.transpose();
  EXPECT_LT((a.origin - b.origin).norm(), 1e-3);
  EXPECT_TRUE(a.direction.isApprox(b.direction, 1e-5));
  EXPECT_EQ(a.hu, b.hu);
}

TEST(CtDicom, EveryCodecIsLossless) {
  const CtVolume ct = smallVolume({16, 12, 9}, oblique());
  for (DicomCodec c : {DicomCodec::Jpeg2000, DicomCodec::JpegLossless, DicomCodec::JpegLs,
                       DicomCodec::Rle, DicomCodec::Deflate}) {
    TempDir dir;
    DicomWriteOptions o;
    o.codec = c;
    writeDicomSeries(ct, (dir.path / "s").string(), o);
    SCOPED_TRACE(int(c));
    expectSameVolume(ct, readCtVolume((dir.path / "s").string()));
  }
}

TEST(CtDicom, AnonymizedNestedExportWithScoutDoseReportAndDicomdir) {
  TempDir dir;
  const CtVolume ct = smallVolume({16, 12, 10}, Eigen::Matrix3d::Identity());
  DicomWriteOptions o;
  o.blankSeriesUid = true;
  o.namesByUid = true;
  o.codec = DicomCodec::Jpeg2000;
  const fs::path root = dir.path / "export";
  fs::create_directories(root / "DICOM");
  writeDicomSeries(ct, (root / "DICOM" / "ST000001").string(), o);
  const fs::path anySlice = fs::directory_iterator(root / "DICOM" / "ST000001")->path();
  EXPECT_NE(anySlice.string().substr(anySlice.string().size() - 4), ".dcm");
  writeDicomLocalizer(ct, anySlice.string(), (root / "DICOM" / "ST000001" / "SCOUT1").string());
  writeDicomDoseReport((root / "DOSE").string());
  writeDicomDir((root / "DICOMDIR").string());
  std::ofstream(root / "README.TXT") << "not DICOM\n";
  const CtVolume back = readCtVolume(root.string());
  expectSameVolume(ct, back);
  ASSERT_FALSE(back.notes.empty());
  EXPECT_NE(back.notes[0].find("localizer"), std::string::npos) << back.notes[0];
  EXPECT_NE(back.notes[0].find("not an image"), std::string::npos) << back.notes[0];
}

// A PACS export on CD (General Purpose CD-R: uncompressed):
// DICOM/ST000001/SE000001/IM000001..., with the DICOMDIR GDCM's generator
// makes of them at the top; the DICOMDIR is skipped.
TEST(CtDicom, ExportWithARealDicomdir) {
  TempDir dir;
  const CtVolume ct = smallVolume({16, 12, 10}, oblique());
  DicomWriteOptions o;
  o.namesFileId = true;
  const fs::path root = dir.path / "CDROM";
  fs::create_directories(root / "DICOM" / "ST000001");
  writeDicomSeries(ct, (root / "DICOM" / "ST000001" / "SE000001").string(), o);
  writeDicomDirOf(root.string());
  ASSERT_TRUE(fs::is_regular_file(root / "DICOMDIR"));
  const CtVolume back = readCtVolume(root.string());
  expectSameVolume(ct, back);
  ASSERT_FALSE(back.notes.empty());
  EXPECT_NE(back.notes[0].find("1 file (not an image)"), std::string::npos) << back.notes[0];
}

TEST(CtDicom, EnhancedMultiFrame) {
  TempDir dir;
  const CtVolume ct = smallVolume({16, 12, 9}, oblique());
  DicomWriteOptions o;
  o.multiFrame = true;
  writeDicomSeries(ct, (dir.path / "mf").string(), o);
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path / "mf"), fs::directory_iterator()), 1);
  expectSameVolume(ct, readCtVolume((dir.path / "mf").string()));
}

// HU linear in the world position: resampling a tilted or unevenly spaced
// stack must give it back exactly (up to rounding) where slices cover.
double linearHu(const Eigen::Vector3d& w) {
  return 3 * w.x() - 2 * w.y() + 4 * w.z() - 1500;  // all below -900 HU: "air" for the reader
}

CtVolume linearVolume(const Eigen::Vector3i& dims, const Eigen::Matrix3d& direction) {
  CtVolume ct = smallVolume(dims, direction);
  for (int k = 0; k < dims.z(); ++k)
    for (int j = 0; j < dims.y(); ++j)
      for (int i = 0; i < dims.x(); ++i)
        ct.hu[std::size_t(ct.index(i, j, k))] =
            std::int16_t(std::lround(linearHu(ct.world(Eigen::Vector3d(i, j, k)))));
  return ct;
}

void expectLinear(const CtVolume& ct, double tolerance) {
  int checked = 0;
  for (std::int64_t v = 0; v < ct.voxels(); ++v) {
    if (ct.hu[std::size_t(v)] == -1024) continue;  // beyond the slices
    const Eigen::Vector3d w = ct.world(ct.ijk(v).cast<double>());
    ASSERT_NEAR(ct.hu[std::size_t(v)], linearHu(w), tolerance) << ct.ijk(v).transpose();
    ++checked;
  }
  EXPECT_GT(checked, ct.voxels() / 2);
}

TEST(CtDicom, GantryTiltIsResampledToTheNormal) {
  TempDir dir;
  // Slices 1.3 mm apart along the normal, each shifted 0.35 mm along y: a 15 deg tilt.
  Eigen::Matrix3d sheared = Eigen::Matrix3d::Identity();
  sheared.col(2) = Eigen::Vector3d(0, std::tan(15 * M_PI / 180), 1);
  CtVolume ct = linearVolume({20, 24, 12}, sheared);
  writeDicomSeries(ct, (dir.path / "tilt").string());
  const CtVolume back = readCtVolume((dir.path / "tilt").string());
  ASSERT_FALSE(back.notes.empty());
  EXPECT_NE(back.notes.back().find("tilt 15.0 deg"), std::string::npos) << back.notes.back();
  EXPECT_TRUE(back.direction.isApprox(Eigen::Matrix3d::Identity(), 1e-9));
  EXPECT_NEAR(back.spacing.z(), 1.3, 1e-6);
  expectLinear(back, 1.01);
}

TEST(CtDicom, UnevenSpacingIsResampledAndGapsRefused) {
  TempDir dir;
  const CtVolume ct = linearVolume({14, 12, 16}, Eigen::Matrix3d::Identity());
  writeDicomSeries(ct, (dir.path / "uneven").string());
  for (int k : {3, 8, 9})  // gaps of two and three spacings
    fs::remove(dir.path / "uneven" / ("slice_000" + std::to_string(k) + ".dcm"));
  const CtVolume back = readCtVolume((dir.path / "uneven").string());
  ASSERT_FALSE(back.notes.empty());
  EXPECT_NE(back.notes.back().find("uneven"), std::string::npos) << back.notes.back();
  EXPECT_EQ(back.dims.z(), 16);
  expectLinear(back, 1.01);
  // Four slices missing in a row is a hole, not unevenness.
  for (int k : {10, 11})
    fs::remove(dir.path / "uneven" / ("slice_00" + std::to_string(k) + ".dcm"));
  expectInputError((dir.path / "uneven").string(), "slices missing");
}

TEST(CtDicom, TwoBlankUidSeriesOfOneGeometryAreRefused) {
  TempDir dir;
  const CtVolume ct = smallVolume({12, 10, 9}, Eigen::Matrix3d::Identity());
  DicomWriteOptions o;
  o.blankSeriesUid = true;
  writeDicomSeries(ct, (dir.path / "a").string(), o);
  fs::create_directory(dir.path / "both");
  for (const auto& f : fs::directory_iterator(dir.path / "a")) {
    fs::copy_file(f.path(), dir.path / "both" / ("1" + f.path().filename().string()));
    fs::copy_file(f.path(), dir.path / "both" / ("2" + f.path().filename().string()));
  }
  expectInputError((dir.path / "both").string(), "same position");
}

// Issue 12: what a header claims (matrix, frames, bits, the stack's voxels
// against the memory budget) is bounded before GDCM is asked for pixels; the
// error names the file and the field.
TEST(CtDicom, HeaderFieldsAreBoundedBeforeAnyPixelIsRead) {
  const CtVolume ct = smallVolume({16, 12, 9}, Eigen::Matrix3d::Identity());
  auto series = [&](const TempDir& dir, bool multiFrame) {
    DicomWriteOptions o;
    o.multiFrame = multiFrame;
    writeDicomSeries(ct, (dir.path / "s").string(), o);
    return fs::directory_iterator(dir.path / "s")->path().string();
  };
  struct Lie {
    std::uint16_t group, element;
    int value;
    bool multiFrame;
    std::string message;
  };
  for (const Lie& lie :
       {Lie{0x0028, 0x0010, 65535, false, "Rows (0028,0010) 65535"},
        Lie{0x0028, 0x0011, 0, false, "Columns (0028,0011) 0"},
        Lie{0x0028, 0x0100, 12, false, "BitsAllocated (0028,0100) 12"},
        Lie{0x0028, 0x0008, 1000000, true, "NumberOfFrames (0028,0008) 1000000"}}) {
    TempDir dir;
    const std::string file = series(dir, lie.multiFrame);
    setDicomHeaderField(file, lie.group, lie.element, lie.value);
    SCOPED_TRACE(lie.message);
    expectInputError((dir.path / "s").string(), lie.message);
    expectInputError((dir.path / "s").string(), fs::path(file).filename().string());
  }
  // The stack as a whole against the memory budget: refused, then read.
  TempDir dir;
  series(dir, false);
  const std::int64_t budget = memoryBudget();
  setMemoryBudget(1000);
  expectInputError((dir.path / "s").string(), "memory budget");
  setMemoryBudget(budget);
  expectSameVolume(ct, readCtVolume((dir.path / "s").string()));
}

// Geometry and HU scaling that are there but not numbers one can use (held-out
// files, session 8): refused naming the file, the field and its text, where
// they once sorted anywhere (NaN position), made every slice "the same
// position" (zero orientation) or saturated every voxel (slope 1e300).
TEST(CtDicom, GeometryAndScalingThatAreNotUsableNumbersAreRefused) {
  const CtVolume ct = smallVolume({16, 12, 9}, Eigen::Matrix3d::Identity());
  struct Lie {
    std::uint16_t group, element;
    std::string value, message;
  };
  for (const Lie& lie : {Lie{0x0020, 0x0032, "nan\\nan\\nan", "ImagePositionPatient (0020,0032)"},
                         Lie{0x0020, 0x0037, "0\\0\\0\\0\\0\\0", "ImageOrientationPatient"},
                         Lie{0x0020, 0x0037, "1\\0\\0\\1\\0\\0", "ImageOrientationPatient"},
                         Lie{0x0028, 0x0030, "0\\0", "PixelSpacing (0028,0030) '0\\0'"},
                         Lie{0x0028, 0x1053, "0", "RescaleSlope (0028,1053) '0'"},
                         Lie{0x0028, 0x1053, "1e300", "RescaleSlope (0028,1053) '1e300'"},
                         Lie{0x0028, 0x1052, "-1e9", "RescaleIntercept (0028,1052) '-1e9'"}}) {
    TempDir dir;
    writeDicomSeries(ct, (dir.path / "s").string(), DicomWriteOptions{});
    const std::string file = fs::directory_iterator(dir.path / "s")->path().string();
    setDicomHeaderText(file, lie.group, lie.element, lie.value);
    SCOPED_TRACE(lie.message);
    expectInputError((dir.path / "s").string(), lie.message);
    expectInputError((dir.path / "s").string(), fs::path(file).filename().string());
  }
}

// Files with a transfer syntax GDCM does not know are not read, and the
// error says so (it once said "no DICOM files in the directory").
TEST(CtDicom, AnUnknownTransferSyntaxIsNamed) {
  const CtVolume ct = smallVolume({16, 12, 9}, Eigen::Matrix3d::Identity());
  TempDir dir;
  writeDicomSeries(ct, (dir.path / "s").string(), DicomWriteOptions{});
  const std::string explicitLittle("1.2.840.10008.1.2.1\0", 20),
      unknown("1.2.3.4.5.6.7.8.9.1\0", 20);
  for (const auto& entry : fs::directory_iterator(dir.path / "s")) {
    std::ifstream in(entry.path(), std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), {});
    in.close();
    const std::size_t at = bytes.find(explicitLittle);
    ASSERT_NE(at, std::string::npos);
    bytes.replace(at, unknown.size(), unknown);
    std::ofstream(entry.path(), std::ios::binary) << bytes;
  }
  expectInputError((dir.path / "s").string(), "transfer syntax 1.2.3.4.5.6.7.8.9.1");
}

}  // namespace
}  // namespace endoguide

namespace endoguide {
namespace {

// The records the sheet prints (CtMetadata) come back from a series GDCM
// wrote with them, in every way the reader is reached, and a slice thickness
// that is not the spacing is the tag's, not the spacing.
TEST(CtDicomRecords, HeaderRecordsRoundTrip) {
  CtVolume ct = testing::smallVolume({12, 10, 9}, oblique());
  ct.metadata.patientId = "EG-0042";
  ct.metadata.studyId = "S17";
  ct.metadata.studyDate = "2026-12-01";
  ct.metadata.sliceThicknessMm = 1.25;  // != the 1.3 mm spacing: read from (0018,0050)
  ct.metadata.contrast = "Iohexol 350";
  for (DicomCodec c : {DicomCodec::Raw, DicomCodec::Jpeg2000}) {
    testing::TempDir dir;
    DicomWriteOptions o;
    o.codec = c;
    o.namesByUid = c != DicomCodec::Raw;
    const std::string s = (dir.path / "s").string();
    writeDicomSeries(ct, s, o);
    for (const CtMetadata& m :
         {readCtVolume(s).metadata, readDicomMetadata(s), readCtMetadata(s)}) {
      EXPECT_EQ(m.format, "DICOM");
      EXPECT_EQ(m.patientId, "EG-0042");
      EXPECT_EQ(m.studyId, "S17");
      EXPECT_EQ(m.studyDate, "2026-12-01");
      ASSERT_TRUE(m.sliceThicknessMm);
      EXPECT_NEAR(*m.sliceThicknessMm, 1.25, 1e-9);
      EXPECT_EQ(m.contrast, "Iohexol 350");
    }
  }
}

// Absent tags stay absent ("not in the header"), never a default. (GDCM's
// writer fills in a missing StudyDate itself, so the date is not tested here.)
TEST(CtDicomRecords, AbsentTagsAreEmpty) {
  CtVolume ct = testing::smallVolume({12, 10, 9}, Eigen::Matrix3d::Identity());
  testing::TempDir dir;
  const std::string s = (dir.path / "s").string();
  writeDicomSeries(ct, s);
  const CtMetadata m = readCtMetadata(s);
  EXPECT_TRUE(m.studyId.empty());
  EXPECT_TRUE(m.contrast.empty());
  EXPECT_EQ(m.patientId, "endoguide");  // the writer's default PatientID
}

// A control byte or a byte of another character set in a header field never reaches the sheet.
TEST(CtDicomRecords, RecordsArePrintableAscii) {
  CtVolume ct = testing::smallVolume({12, 10, 9}, Eigen::Matrix3d::Identity());
  ct.metadata.patientId = std::string("M\xfcller\x01X");
  testing::TempDir dir;
  const std::string s = (dir.path / "s").string();
  writeDicomSeries(ct, s);
  const std::string id = readCtMetadata(s).patientId;
  for (char c : id) EXPECT_TRUE(c >= 0x20 && c < 0x7f) << int(c);
  EXPECT_EQ(id, "M?ller X");
}

}  // namespace
}  // namespace endoguide
