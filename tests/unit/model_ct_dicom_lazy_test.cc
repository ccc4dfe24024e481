// GDCM (its libraries and its dictionary's static initializers, ~50 ms of
// every start) loads with the first DICOM read or write, from
// libendoguide_dicom.so beside the binary (issue 17).
#include <gtest/gtest.h>

#include "model/base/error.h"
#include "model/ct/ct_dicom.h"
#include "model/ct/ct_dicom_write.h"
#include "tests/unit/lazy_module_util.h"
#include "tests/unit/model_ct_util.h"
#include "tests/unit/model_test_util.h"

namespace endoguide {
namespace {

using testing::libraryMapped;

TEST(LazyDicom, GdcmIsMappedOnlyOnceDicomIsUsed) {
  if (!testing::inFreshProcess()) {
    EXPECT_EQ(testing::runAlone("LazyDicom.GdcmIsMappedOnlyOnceDicomIsUsed"), 0);
    return;
  }
  ASSERT_TRUE(libraryMapped("libc.so"));  // the check sees what is loaded
  EXPECT_FALSE(libraryMapped("libgdcmMSFF.so"));
  EXPECT_FALSE(libraryMapped("libgdcmDSED.so"));
  EXPECT_FALSE(libraryMapped("libendoguide_dicom.so"));
  testing::TempDir d;
  const CtVolume ct = testing::smallVolume(Eigen::Vector3i(12, 10, 9), Eigen::Matrix3d::Identity());
  writeDicomSeries(ct, (d.path / "series").string());
  EXPECT_TRUE(libraryMapped("libendoguide_dicom.so"));
  EXPECT_TRUE(libraryMapped("libgdcmMSFF.so"));
  const CtVolume back = readDicomSeries((d.path / "series").string());
  EXPECT_EQ(back.dims, ct.dims);
  EXPECT_EQ(back.hu, ct.hu);
}

// Errors cross the module as data and are thrown as before: InputError
// naming the file (exit 2), in a process that loads the module for it.
TEST(LazyDicom, ModuleErrorsAreInputErrorsNamingTheFile) {
  testing::TempDir d;
  const std::string missing = (d.path / "none.dcm").string();
  try {
    setDicomHeaderField(missing, 0x0028, 0x0010, 7);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), missing + ": cannot read DICOM file");
  }
}

}  // namespace
}  // namespace endoguide
