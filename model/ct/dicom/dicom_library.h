#pragma once
// What model/ct's DICOM reader and writer (ct_dicom.h, ct_dicom_write.h) ask
// of GDCM, in its own module (libendoguide_dicom.so, loaded on first use:
// model/base/lazy_module.h), so that only a process that reads or writes
// DICOM maps GDCM and runs its dictionary's static initializers. std and
// primitive types only across the boundary; errors come back as data. The
// decisions (which files form the stack, the bounds, the messages) stay in
// ct_dicom.cc: this is GDCM's side only.
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "model/base/lazy_module.h"

namespace endoguide {

// A data element's tag as (group << 16) | element.
constexpr std::uint32_t dicomTag(std::uint16_t group, std::uint16_t element) {
  return std::uint32_t(group) << 16 | element;
}

// gdcm::Scanner's view of files: per file, whether GDCM could read it and
// each asked tag's value (nullopt: not in the file).
struct DicomScan {
  std::vector<bool> readable;                                   // (files)
  std::vector<std::vector<std::optional<std::string>>> values;  // (files) x (tags)
};

// One image as gdcm::ImageReader reads it.
struct DicomImageData {
  enum Scalar { kOther, kInt8, kUint8, kInt16, kUint16, kInt32, kUint32 };
  ModuleError error;  // GDCM threw (kRuntime)
  bool read = false;  // false: corrupt or unreadable (nothing below is set)
  unsigned dimensions = 0;
  std::array<unsigned, 3> dims{};  // columns, rows, frames (1 for 2D)
  std::array<double, 6> cosines{};
  std::array<double, 3> spacing{}, origin{};
  int samplesPerPixel = 0;
  Scalar scalar = kOther;
  int pixelSize = 0;  // bytes a pixel
  double slope = 1, intercept = 0;
  // With pixels asked for, one sample a pixel and the expected size:
  bool bufferRead = false;      // GetBuffer succeeded
  std::vector<char> buffer;     // the decoded pixels
  bool deflated = false;        // deflated transfer syntax (the file is smaller than its pixels)
  std::int64_t rawLength = -1;  // the pixel element's length as stored, -1 if encapsulated
  // Enhanced CT: Per-frame Functional Groups > Plane Position, empty if absent.
  std::vector<std::array<double, 3>> framePositions;
};

// A 16-bit image to write: `planes` planes of columns x rows (i fastest).
struct DicomImageOut {
  int columns = 0, rows = 0, planes = 1;
  std::array<double, 3> spacing{}, origin{};
  std::array<double, 6> cosines{};  // row and column directions
  const std::int16_t* hu = nullptr;
};

// One text data element to set: VR as DICOM spells it ("UI", "CS", ...).
struct DicomField {
  std::uint16_t group = 0, element = 0;
  std::string value, vr;
};

class DicomLibrary {
 public:
  virtual ~DicomLibrary() = default;
  // Every file under `directory`, nested directories too (gdcm::Directory).
  virtual ModuleError listFiles(const std::string& directory, std::vector<std::string>* files) = 0;
  // kInput (no `where`): the scanner failed.
  virtual ModuleError scan(const std::vector<std::string>& files,
                           const std::vector<std::uint32_t>& tags, DicomScan* out) = 0;
  // The image's header; with `pixels`, also its decoded pixels when it has one
  // sample a pixel and columns x rows x frames of them, and its frame positions.
  virtual DicomImageData readImage(const std::string& file, bool pixels, unsigned columns,
                                   unsigned rows, unsigned frames) = 0;

  // A new UID (gdcm::UIDGenerator).
  virtual std::string newUid() = 0;
  // Writes `image` with `fields` to `file`; codec as DicomCodec (ct_dicom_write.h).
  virtual ModuleError writeImage(const DicomImageOut& image, const std::vector<DicomField>& fields,
                                 int codec, const std::string& file) = 0;
  // Writes an object of `fields` only (explicit VR little endian).
  virtual ModuleError writeObject(const std::vector<DicomField>& fields,
                                  const std::string& file) = 0;
  // A text element's value, trailing blanks and NULs dropped ("" if absent).
  virtual ModuleError readText(const std::string& file, std::uint16_t group, std::uint16_t element,
                               std::string* value) = 0;
  // Rewrites `file` with the element set: a US element to `number` as 16
  // bits if given, else the element to `text` in its own VR.
  virtual ModuleError rewriteField(const std::string& file, std::uint16_t group,
                                   std::uint16_t element, std::optional<int> number,
                                   const std::string& text) = 0;
  // root/DICOMDIR of every DICOM file under root (gdcm::DICOMDIRGenerator).
  virtual ModuleError writeDicomDirOf(const std::string& root) = 0;
};

// The module's one export: the process's library (never deleted).
extern "C" DicomLibrary* endoguide_dicom_library();
inline constexpr const char* kDicomModule = "libendoguide_dicom.so";
inline constexpr const char* kDicomFactory = "endoguide_dicom_library";

// The executable's side (model/ct/ct_dicom.cc): the module's library,
// loaded with the first call (thread-safe). Its errors are thrown with
// throwModuleError (model/base/lazy_module.h).
DicomLibrary& dicomLibrary();

}  // namespace endoguide
