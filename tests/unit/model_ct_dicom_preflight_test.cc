// DICOM element lengths checked before GDCM parses a file (issue 12): files
// GDCM wrote pass in every codec; the same files with one length that lies,
// nesting past the limit or cut short are refused naming the element; files
// that are not DICOM are skipped, and a series with one is still read.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "model/base/error.h"
#include "model/ct/ct_dicom_write.h"
#include "model/ct/ct_io.h"
#include "model/ct/dicom_preflight.h"
#include "tests/unit/model_ct_util.h"
#include "tests/unit/model_test_util.h"

namespace endoguide {
namespace {

namespace fs = std::filesystem;
using testing::smallVolume;
using testing::TempDir;

CtVolume vol() {
  return smallVolume({16, 12, 9}, Eigen::Matrix3d::Identity());
}

std::string bytesOf(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

void write(const fs::path& file, const std::string& bytes) {
  std::ofstream(file, std::ios::binary) << bytes;
}

std::string refusal(const fs::path& file) {
  try {
    checkDicomFile(file.string());
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// The offset of the pixel data element (7fe0,0010) little endian, explicit VR.
std::size_t pixelData(const std::string& bytes) {
  const char tag[] = {char(0xe0), char(0x7f), 0x10, 0x00, 'O'};
  const std::size_t at = bytes.rfind(std::string(tag, 5));
  EXPECT_NE(at, std::string::npos);
  return at;
}

TEST(DicomPreflight, EveryCodecGdcmWritesPasses) {
  for (DicomCodec codec : {DicomCodec::Raw, DicomCodec::Jpeg2000, DicomCodec::JpegLossless,
                           DicomCodec::JpegLs, DicomCodec::Rle, DicomCodec::Deflate}) {
    TempDir dir;
    writeDicomSeries(vol(), (dir.path / "s").string(), {codec});
    for (const auto& f : fs::directory_iterator(dir.path / "s"))
      EXPECT_TRUE(checkDicomFile(f.path().string())) << f.path() << " codec " << int(codec);
  }
  TempDir dir;
  DicomWriteOptions enhanced;
  enhanced.multiFrame = true;  // functional group sequences, nested items
  writeDicomSeries(vol(), (dir.path / "m").string(), enhanced);
  writeDicomDoseReport((dir.path / "m" / "dose.dcm").string());  // SR content tree
  for (const auto& f : fs::directory_iterator(dir.path / "m"))
    EXPECT_TRUE(checkDicomFile(f.path().string())) << f.path();
}

TEST(DicomPreflight, ALengthBeyondTheFileIsRefusedNamingTheElement) {
  TempDir dir;
  writeDicomSeries(vol(), (dir.path / "s").string());
  const fs::path slice = dir.path / "s" / "slice_0000.dcm";
  std::string bytes = bytesOf(slice);
  const std::size_t at = pixelData(bytes);
  const std::uint32_t huge = 0x40000000;  // 1 GiB in a file of a few kB
  std::memcpy(&bytes[at + 8], &huge, 4);
  write(slice, bytes);
  const std::string why = refusal(slice);
  EXPECT_NE(why.find("(7fe0,0010)"), std::string::npos) << why;
  EXPECT_NE(why.find("length 1073741824"), std::string::npos) << why;
  EXPECT_NE(why.find(slice.string()), std::string::npos) << why;
  // The series reader refuses it before GDCM sees it (exit 2, not bad_alloc).
  EXPECT_THROW(readCtVolume((dir.path / "s").string()), InputError);

  // Cut short inside the pixel data: the length no longer fits either.
  write(slice, bytesOf(dir.path / "s" / "slice_0001.dcm").substr(0, at + 200));
  EXPECT_NE(refusal(slice).find("(7fe0,0010)"), std::string::npos);
}

// PS3.10 puts group 0002 right after "DICM". Without it GDCM guesses the
// byte order; the fuzz input (session 7) read (0250,0000) big endian and
// allocated 1.6 GB. A real slice with its meta group's first tag renumbered
// (0002 -> 5002) and the fuzz input itself are refused; the real slice passes.
TEST(DicomPreflight, APart10FileWithoutItsMetaGroupIsRefused) {
  TempDir dir;
  writeDicomSeries(vol(), (dir.path / "s").string());
  const fs::path slice = dir.path / "s" / "slice_0000.dcm";
  EXPECT_EQ(refusal(slice), "");
  std::string bytes = bytesOf(slice);
  ASSERT_EQ(bytes.substr(128, 6), std::string("DICM\x02\x00", 6));
  bytes[132] = 0x02, bytes[133] = 0x50;
  write(slice, bytes);
  const std::string why = refusal(slice);
  EXPECT_NE(why.find("(5002,"), std::string::npos) << why;
  EXPECT_NE(why.find("no file meta information"), std::string::npos) << why;
  const fs::path fuzz = fs::path(ENDOGUIDE_SOURCE_DIR) / "tests/fuzz/corpus/dicom" /
                        "oom-no-meta-group-big-endian-guess";
  EXPECT_NE(refusal(fuzz).find("no file meta information"), std::string::npos);
}

TEST(DicomPreflight, AFileEndingInOrRightAfterTheMetaGroupIsRefused) {
  // GDCM aborts (an assert) on those: fuzz_dicom found a file cut after the
  // group length; any cut from the preamble up to the first data set element
  // header must be refused before GDCM sees it.
  TempDir dir;
  writeDicomSeries(vol(), (dir.path / "s").string());
  const std::string bytes = bytesOf(dir.path / "s" / "slice_0000.dcm");
  const std::size_t dataSet = bytes.find(std::string("\x08\x00", 2), 132);  // group 0008
  ASSERT_NE(dataSet, std::string::npos);
  const fs::path cut = dir.path / "cut.dcm";
  for (std::size_t n = 133; n < dataSet + 8; ++n) {
    write(cut, bytes.substr(0, n));
    EXPECT_NE(refusal(cut), "") << "cut at byte " << n;
  }
  write(cut, bytes.substr(0, dataSet + 8 + 200));  // into the data set: GDCM copes
  EXPECT_EQ(refusal(cut).find("meta information"), std::string::npos);
  // A meta element without a valid VR (fuzz: GDCM then allocated 775 MB).
  std::string bad = bytes;
  const std::size_t syntax = bad.find(std::string("\x02\x00\x10\x00UI", 6));
  ASSERT_NE(syntax, std::string::npos);
  bad[syntax + 5] = '@';
  write(cut, bad);
  EXPECT_NE(refusal(cut).find("(0002,0010)"), std::string::npos) << refusal(cut);
  EXPECT_NE(refusal(cut).find("no valid VR"), std::string::npos);
  // A data set element with a VR no table has (fuzz: "NN", GDCM allocated 2 GB).
  bad = bytes;
  const std::size_t name = bad.find(std::string("\x10\x00\x10\x00PN", 6));
  ASSERT_NE(name, std::string::npos);
  bad[name + 4] = 'N';
  write(cut, bad);
  EXPECT_NE(refusal(cut).find("unknown VR 'NN'"), std::string::npos) << refusal(cut);
  // 1-7 stray bytes after the last element (fuzz: GDCM asserts on the partial header).
  for (int stray = 1; stray < 8; ++stray) {
    write(cut, bytes.substr(0, pixelData(bytes)) + std::string(std::size_t(stray), '\0'));
    EXPECT_NE(refusal(cut).find("inside an element header"), std::string::npos) << stray;
  }
}

TEST(DicomPreflight, NestingBeyondTheLimitIsRefused) {
  TempDir dir;
  writeDicomSeries(vol(), (dir.path / "s").string());
  const std::string bytes = bytesOf(dir.path / "s" / "slice_0000.dcm");
  const std::size_t at = pixelData(bytes);
  // Before the pixel data: (0040,a730) SQ undefined, one item undefined, ...
  auto nested = [&](int depth) {
    std::string sq;
    const char open[] = {0x40, 0x00, 0x30,       char(0xa7), 'S',  'Q',        0,  0,  -1, -1,
                         -1,   -1,   char(0xfe), char(0xff), 0x00, char(0xe0), -1, -1, -1, -1};
    const char close[] = {char(0xfe), char(0xff), 0x0d,       char(0xe0), 0, 0, 0, 0,
                          char(0xfe), char(0xff), char(0xdd), char(0xe0), 0, 0, 0, 0};
    for (int i = 0; i < depth; ++i) sq.append(open, sizeof open);
    for (int i = 0; i < depth; ++i) sq.append(close, sizeof close);
    return bytes.substr(0, at) + sq + bytes.substr(at);
  };
  const fs::path file = dir.path / "nested.dcm";
  write(file, nested(kMaxDicomNesting));
  EXPECT_EQ(refusal(file), "");
  EXPECT_TRUE(checkDicomFile(file.string()));
  write(file, nested(kMaxDicomNesting + 1));
  EXPECT_NE(refusal(file).find("nested deeper than 32"), std::string::npos) << refusal(file);
}

TEST(DicomPreflight, FilesThatAreNotDicomAreSkipped) {
  TempDir dir;
  writeDicomSeries(vol(), (dir.path / "s").string());
  const fs::path readme = dir.path / "s" / "README.TXT";
  write(readme, "Exported by a PACS viewer. Open index.html to browse the study.\n");
  EXPECT_FALSE(checkDicomFile(readme.string()));
  const fs::path bare = dir.path / "s" / "noise";  // starts like group 0008, then lies
  write(bare, std::string("\x08\x00\x05\x00\xff\xff\xff\x7f", 8) + "ISO_IR 100");
  EXPECT_FALSE(checkDicomFile(bare.string()));
  EXPECT_FALSE(checkDicomFile((dir.path / "absent.dcm").string()));
  EXPECT_EQ(readCtVolume((dir.path / "s").string()).dims, vol().dims);
}

}  // namespace
}  // namespace endoguide
