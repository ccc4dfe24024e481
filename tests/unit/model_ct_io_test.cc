// CT readers and writers (issue 6): round trips keep voxels and geometry;
// files written by hand (NIfTI bytes, MetaImage and NRRD headers) land in
// the LPS world frame where their formats say; broken input is InputError.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "model/base/error.h"
#include "model/ct/ct_dicom.h"
#include "model/ct/ct_dicom_write.h"
#include "model/ct/ct_io.h"
#include "model/ct/ct_segmentation.h"
#include "tests/unit/model_ct_util.h"
#include "tests/unit/model_test_util.h"

namespace endoguide {
namespace {

namespace fs = std::filesystem;
using testing::smallVolume;
using testing::TempDir;

Eigen::Matrix3d oblique() {
  return (Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

void expectSameVolume(const CtVolume& a, const CtVolume& b) {
  ASSERT_EQ(a.dims, b.dims);
  EXPECT_TRUE(a.spacing.isApprox(b.spacing, 1e-5)) << b.spacing.transpose();
  // Same world position of every corner voxel (storage order may differ).
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector3d ijk((c & 1) ? a.dims.x() - 1 : 0, (c & 2) ? a.dims.y() - 1 : 0,
                              (c & 4) ? a.dims.z() - 1 : 0);
    EXPECT_LT((a.world(ijk) - b.world(ijk)).norm(), 1e-3) << c;
  }
  EXPECT_EQ(a.hu, b.hu);
}

TEST(CtIo, NiftiRoundTripKeepsGeometry) {
  TempDir dir;
  for (const char* name : {"a.nii", "a.nii.gz"}) {
    const CtVolume ct = smallVolume({12, 10, 9}, oblique());
    const std::string path = (dir.path / name).string();
    writeNifti(ct, path);
    expectSameVolume(ct, readCtVolume(path));
  }
}

TEST(CtIo, DicomRoundTripKeepsGeometry) {
  TempDir dir;
  const CtVolume ct = smallVolume({12, 10, 9}, oblique());
  writeDicomSeries(ct, (dir.path / "series").string());
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path / "series"), fs::directory_iterator()),
            9);
  expectSameVolume(ct, readCtVolume((dir.path / "series").string()));
}

TEST(CtIo, MixedDicomSeriesAreRefusedWithTheirList) {
  TempDir dir;
  writeDicomSeries(smallVolume({12, 10, 9}, Eigen::Matrix3d::Identity()),
                   (dir.path / "a").string());
  writeDicomSeries(smallVolume({12, 10, 8}, Eigen::Matrix3d::Identity()),
                   (dir.path / "b").string());
  fs::create_directory(dir.path / "mixed");
  for (const char* s : {"a", "b"})
    for (const auto& f : fs::directory_iterator(dir.path / s))
      fs::copy_file(f.path(), dir.path / "mixed" / (std::string(s) + f.path().filename().string()));
  try {
    readCtVolume((dir.path / "mixed").string());
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("2 series"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("(9 files)"), std::string::npos) << e.what();
  }
}

// NIfTI-1 bytes by hand: sform (RAS) with flips, one bright voxel.
// `unitsPerMm`, `units`: the lengths written in another space unit (xyzt_units).
std::string handNifti(const TempDir& dir, short nz, float pixdim, float unitsPerMm = 1,
                      char units = 0) {
  std::vector<char> h(352, 0);
  auto put = [&](int at, auto v) { std::memcpy(h.data() + at, &v, sizeof v); };
  put(0, std::int32_t(348));
  const std::int16_t dim[8] = {3, 10, 12, nz, 1, 1, 1, 1};
  std::memcpy(h.data() + 40, dim, sizeof dim);
  put(70, std::int16_t(4)), put(72, std::int16_t(16));
  const float u = unitsPerMm;
  const float pix[8] = {1, pixdim * u, 0.6f * u, 0.7f * u, 1, 1, 1, 1};
  std::memcpy(h.data() + 76, pix, sizeof pix);
  put(108, 352.0f), put(112, 1.0f), put(116, 0.0f);
  put(254, std::int16_t(1));  // sform_code
  const float srow[12] = {-0.5f * u, 0, 0, 10 * u, 0, -0.6f * u, 0, 20 * u, 0, 0, 0.7f * u, 30 * u};
  h[123] = units;
  std::memcpy(h.data() + 280, srow, sizeof srow);
  std::memcpy(h.data() + 344, "n+1\0", 4);
  std::vector<std::int16_t> v(std::size_t(10 * 12 * nz), -1000);
  if (nz > 3) v[std::size_t(1 + 10 * (2 + 12 * 3))] = 500;  // voxel (1, 2, 3)
  const std::string path = (dir.path / "hand.nii").string();
  std::ofstream out(path, std::ios::binary);
  out.write(h.data(), std::streamsize(h.size()));
  out.write(reinterpret_cast<const char*>(v.data()), std::streamsize(2 * v.size()));
  return path;
}

// The voxel holding the maximum, in world coordinates.
Eigen::Vector3d brightest(const CtVolume& ct) {
  const auto it = std::max_element(ct.hu.begin(), ct.hu.end());
  return ct.world(ct.ijk(it - ct.hu.begin()).cast<double>());
}

TEST(CtIo, NiftiSformIsFlippedFromRasToLps) {
  TempDir dir;
  const CtVolume ct = readCtVolume(handNifti(dir, 14, 0.5f));
  // RAS of voxel (1,2,3) = (-0.5*1 + 10, -0.6*2 + 20, 0.7*3 + 30); LPS flips x and y.
  EXPECT_LT((brightest(ct) - Eigen::Vector3d(-9.5, -18.8, 32.1)).norm(), 1e-4)
      << brightest(ct).transpose();
  EXPECT_NEAR(ct.spacing.x(), 0.5, 1e-6);
}

TEST(CtIo, MetaImageAndNrrdHeadersByHand) {
  TempDir dir;
  std::vector<std::int16_t> v(10 * 12 * 14, -1000);
  v[std::size_t(1 + 10 * (2 + 12 * 3))] = 500;
  const std::string raw(reinterpret_cast<const char*>(v.data()), 2 * v.size());
  // MetaImage (LPS): the i axis along +y, j along -x.
  const std::string mha = dir.file(
      "a.mha",
      "ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = False\n"
      "TransformMatrix = 0 1 0 -1 0 0 0 0 1\nOffset = 5 6 7\nElementSpacing = 0.5 0.6 0.7\n"
      "DimSize = 10 12 14\nElementType = MET_SHORT\nElementDataFile = LOCAL\n" +
          raw);
  EXPECT_LT((brightest(readCtVolume(mha)) - Eigen::Vector3d(5 - 1.2, 6 + 0.5, 7 + 2.1)).norm(),
            1e-4);
  // NRRD in RAS: flipped to LPS.
  const std::string nrrd = dir.file(
      "a.nrrd",
      "NRRD0004\ntype: short\ndimension: 3\nspace: right-anterior-superior\nsizes: 10 12 14\n"
      "space directions: (0.5,0,0) (0,0.6,0) (0,0,0.7)\nendian: little\nencoding: raw\n"
      "space origin: (5,6,7)\n\n" +
          raw);
  EXPECT_LT((brightest(readCtVolume(nrrd)) - Eigen::Vector3d(-5.5, -7.2, 9.1)).norm(), 1e-4)
      << brightest(readCtVolume(nrrd)).transpose();
}

void expectInputError(const std::string& path, const std::string& fragment) {
  try {
    readCtVolume(path);
    ADD_FAILURE() << path << ": no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
  }
}

TEST(CtIo, BrokenFilesAreInputErrors) {
  TempDir dir;
  expectInputError(handNifti(dir, 1, 0.5f), "2D");
  expectInputError(handNifti(dir, 14, 0.0f), "spacing");
  expectInputError(handNifti(dir, 14, std::nanf("")), "field 'pixdim[1]': nan");
  expectInputError(dir.file("text.nii", "this is not an image\n"), "NIfTI");
  expectInputError((dir.path / "missing.nii.gz").string(), "not found");
  // Truncated: half a gzipped file.
  const CtVolume ct = smallVolume({40, 40, 30}, Eigen::Matrix3d::Identity());
  const std::string gz = (dir.path / "t.nii.gz").string();
  writeNifti(ct, gz);
  fs::resize_file(gz, fs::file_size(gz) / 2);
  expectInputError(gz, "t.nii.gz");
  expectInputError(gz, "truncated");  // VTK once filled the rest with zeros
  const std::string nii = (dir.path / "t.nii").string();
  writeNifti(ct, nii);
  fs::resize_file(nii, fs::file_size(nii) / 2);
  expectInputError(nii, "t.nii");
  // No air: not a CT in HU.
  CtVolume flat = ct;
  std::fill(flat.hu.begin(), flat.hu.end(), std::int16_t(40));
  writeNifti(flat, (dir.path / "flat.nii").string());
  expectInputError((dir.path / "flat.nii").string(), "no air");
  // A DICOM series with one slice cut short.
  writeDicomSeries(ct, (dir.path / "cut").string());
  fs::resize_file(dir.path / "cut" / "slice_0004.dcm", 2000);
  expectInputError((dir.path / "cut").string(), "cut");
  // A directory without DICOM files.
  fs::create_directory(dir.path / "empty");
  expectInputError((dir.path / "empty").string(), "no DICOM");
}

// The same image in metres, millimetres and microns (xyzt_units 1, 2, 3) is
// the same volume in mm; an unknown unit (0) is taken as mm, a unit NIfTI
// does not have is refused.
TEST(CtIo, NiftiSpaceUnitsAreConvertedToMm) {
  TempDir mmDir, mDir, umDir, badDir;
  const CtVolume mm = readCtVolume(handNifti(mmDir, 14, 0.5f, 1, 2));
  const CtVolume m = readCtVolume(handNifti(mDir, 14, 0.5f, 1e-3f, 1));
  const CtVolume um = readCtVolume(handNifti(umDir, 14, 0.5f, 1e3f, 3));
  for (const CtVolume* other : {&m, &um}) {
    EXPECT_TRUE(other->spacing.isApprox(mm.spacing, 1e-5)) << other->spacing.transpose();
    EXPECT_LT((brightest(*other) - brightest(mm)).norm(), 1e-3) << brightest(*other).transpose();
  }
  EXPECT_LT((brightest(mm) - Eigen::Vector3d(-9.5, -18.8, 32.1)).norm(), 1e-4);
  expectInputError(handNifti(badDir, 14, 0.5f, 1, 5), "xyzt_units");
}

TEST(CtIo, DetachedNrrdHeadersNameOneFileBesideThem) {
  TempDir dir;
  std::vector<std::int16_t> v(10 * 12 * 14, -1000);
  v[std::size_t(1 + 10 * (2 + 12 * 3))] = 500;
  dir.file("a.raw", std::string(reinterpret_cast<const char*>(v.data()), 2 * v.size()));
  const std::string head =
      "NRRD0004\ntype: short\ndimension: 3\nsizes: 10 12 14\nspacings: 0.5 0.6 0.7\n"
      "endian: little\nencoding: raw\n";
  for (const char* key : {"data file", "datafile"}) {
    const std::string nhdr = dir.file("a.nhdr", head + key + ": a.raw\n");
    EXPECT_LT((brightest(readCtVolume(nhdr)) - Eigen::Vector3d(0.5, 1.2, 2.1)).norm(), 1e-4)
        << key << ": " << brightest(readCtVolume(nhdr)).transpose();
  }
  expectInputError(dir.file("two.nhdr", head + "data file: a.raw\ndatafile: b.raw\n"),
                   "one data file");
  expectInputError(dir.file("abs.nhdr", head + "data file: /etc/passwd\n"), "beside the header");
  expectInputError(dir.file("none.nhdr", head + "datafile: b.raw\n"), "not found");
  // "name:value" is no NRRD field (VTK skips it: here it read the header as voxels).
  expectInputError(dir.file("colon.nhdr", head + "data file:a.raw\n"), "write 'field: value'");
  EXPECT_NO_THROW(readCtVolume(dir.file("kv.nhdr", head + "data file: a.raw\nnote:=a key\n")));
  // No line end after the last field: VTK's reader would loop forever.
  expectInputError(dir.file("end.nhdr", head + "data file: a.raw"), "no line end");
}

// MetaIO reads LOCAL, Local and local as "the data follow"; any other case
// is a file name to it (fuzz: it leaked the stream it opened for "LOcAL").
TEST(CtIo, MetaImageLocalIsSpelledAsMetaIoSpellsIt) {
  TempDir dir;
  const std::vector<std::int16_t> air(10 * 12 * 14, -1000);
  const std::string raw(reinterpret_cast<const char*>(air.data()), 2 * air.size());
  const std::string head =
      "ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = False\n"
      "ElementSpacing = 1 1 1\nDimSize = 10 12 14\nElementType = MET_SHORT\nElementDataFile = ";
  for (const char* local : {"LOCAL", "Local", "local"})
    EXPECT_EQ(readCtVolume(dir.file("a.mha", head + local + "\n" + raw)).dims,
              Eigen::Vector3i(10, 12, 14))
        << local;
  expectInputError(dir.file("b.mha", head + "LOcAL\n" + raw), "'LOcAL' not found");
}

TEST(CtIo, SeedOutsideOrNotInAirIsRefused) {
  const SyntheticCt& s = testing::syntheticCt08();
  EXPECT_THROW(segmentAirway(s.ct, s.ct.origin - Eigen::Vector3d(50, 0, 0)), InputError);
  EXPECT_THROW(segmentAirway(s.ct, s.lesionCenter), InputError);
}

}  // namespace
}  // namespace endoguide

namespace endoguide {
namespace {

// NIfTI carries no patient, study, date, thickness or contrast: all absent
// ("not in the header"), from the header alone and from the full read; its
// descrip comes back as the description.
TEST(CtIoRecords, NiftiHasOnlyItsDescrip) {
  CtVolume ct = testing::smallVolume({12, 10, 9}, Eigen::Matrix3d::Identity());
  testing::TempDir dir;
  // (Without one, VTK's writer puts its own name in descrip.)
  for (const std::string descrip : {"chest CT", "chest CT 1 mm, lung kernel"}) {
    ct.metadata.description = descrip;
    const std::string f = (dir.path / (descrip.size() < 10 ? "a.nii.gz" : "b.nii")).string();
    writeNifti(ct, f);
    for (const CtMetadata& m : {readCtMetadata(f), readCtVolume(f).metadata}) {
      EXPECT_EQ(m.format, "NIfTI");
      EXPECT_TRUE(m.patientId.empty() && m.studyId.empty() && m.studyDate.empty() &&
                  m.contrast.empty());
      EXPECT_FALSE(m.sliceThicknessMm);
      EXPECT_EQ(m.description, descrip);
    }
  }
}

}  // namespace
}  // namespace endoguide
