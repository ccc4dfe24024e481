#include "model/ct/ct_dicom_write.h"

// GDCM itself is in libendoguide_dicom.so, loaded with the first DICOM
// written (model/ct/dicom/dicom_library.h).
#include <unistd.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cstdio>
#include <filesystem>

#include "model/base/error.h"
#include "model/ct/dicom/dicom_library.h"

namespace endoguide {

namespace fs = std::filesystem;

namespace {

// A text element as DicomLibrary writes it.
DicomField field(std::uint16_t group, std::uint16_t element, std::string value, const char* vr) {
  return {group, element, std::move(value), vr};
}

constexpr const char* kCtImageStorage = "1.2.840.10008.5.1.4.1.1.2";
constexpr const char* kEnhancedCtImageStorage = "1.2.840.10008.5.1.4.1.1.2.1";

struct SeriesUids {
  std::string study, series, frame;
};

// `planes` planes of ct starting at plane k0, as DicomLibrary writes them.
DicomImageOut imageOf(const CtVolume& ct, int k0, int planes) {
  DicomImageOut image;
  image.columns = ct.dims.x();
  image.rows = ct.dims.y();
  image.planes = planes;
  image.spacing = {ct.spacing.x(), ct.spacing.y(), ct.spacing.z()};
  const Eigen::Vector3d o = ct.world(Eigen::Vector3d(0, 0, k0));
  image.origin = {o.x(), o.y(), o.z()};
  image.cosines = {ct.direction(0, 0), ct.direction(1, 0), ct.direction(2, 0),
                   ct.direction(0, 1), ct.direction(1, 1), ct.direction(2, 1)};
  image.hu = ct.hu.data() + std::size_t(ct.dims.x()) * ct.dims.y() * std::size_t(k0);
  return image;
}

void writeImage(const CtVolume& ct, int k0, int planes, const std::vector<DicomField>& fields,
                DicomCodec codec, const fs::path& file) {
  throwModuleError(
      dicomLibrary().writeImage(imageOf(ct, k0, planes), fields, int(codec), file.string()),
      file.string());
}

void writePlanes(const CtVolume& ct, int k0, int planes, const SeriesUids& uids,
                 const DicomWriteOptions& o, const fs::path& dir, int index) {
  const std::string instance = dicomLibrary().newUid();
  std::vector<DicomField> ds;
  ds.push_back(field(0x0008, 0x0016, planes > 1 ? kEnhancedCtImageStorage : kCtImageStorage, "UI"));
  ds.push_back(field(0x0008, 0x0018, instance, "UI"));
  ds.push_back(field(0x0008, 0x0008, "ORIGINAL\\PRIMARY\\AXIAL", "CS"));
  ds.push_back(field(0x0008, 0x0060, "CT", "CS"));
  ds.push_back(field(0x0010, 0x0010, "Synthetic^CT", "PN"));
  const CtMetadata& m = ct.metadata;
  ds.push_back(field(0x0010, 0x0020, m.patientId.empty() ? "endoguide" : m.patientId, "LO"));
  if (!m.studyId.empty()) ds.push_back(field(0x0020, 0x0010, m.studyId, "SH"));
  if (!m.studyDate.empty()) {  // DA: YYYYMMDD
    std::string date = m.studyDate;
    date.erase(std::remove(date.begin(), date.end(), '-'), date.end());
    ds.push_back(field(0x0008, 0x0020, date, "DA"));
  }
  if (!m.contrast.empty()) ds.push_back(field(0x0018, 0x0010, m.contrast, "LO"));
  ds.push_back(field(0x0020, 0x000d, uids.study, "UI"));
  ds.push_back(field(0x0020, 0x000e, o.blankSeriesUid ? "" : uids.series, "UI"));
  ds.push_back(field(0x0020, 0x0052, uids.frame, "UI"));
  ds.push_back(field(0x0020, 0x0013, std::to_string(index + 1), "IS"));
  char thickness[32];
  std::snprintf(thickness, sizeof thickness, "%.6g", m.sliceThicknessMm.value_or(ct.spacing.z()));
  ds.push_back(field(0x0018, 0x0050, thickness, "DS"));
  char name[40];
  if (o.namesFileId)
    std::snprintf(name, sizeof name, "IM%06d", index + 1);
  else
    std::snprintf(name, sizeof name, "slice_%04d.dcm", index);
  writeImage(ct, k0, planes, ds, o.codec, dir / (o.namesByUid ? instance : std::string(name)));
}

}  // namespace

void writeDicomSeries(const CtVolume& ct, const std::string& directory,
                      const DicomWriteOptions& o) {
  const fs::path target = fs::path(directory).lexically_normal();
  const fs::path name =
      target.filename().empty() ? target.parent_path().filename() : target.filename();
  const fs::path parent = fs::absolute(target).parent_path();
  if (fs::exists(target) && !(fs::is_directory(target) && fs::is_empty(target)))
    throw inputError(directory, 0, "output directory exists and is not empty");
  if (!fs::is_directory(parent)) throw inputError(directory, 0, "parent directory does not exist");
  const fs::path tmp = parent / ("." + name.string() + ".tmp" + std::to_string(getpid()));
  try {
    fs::create_directories(tmp);
    DicomLibrary& dicom = dicomLibrary();
    const SeriesUids uids{dicom.newUid(), dicom.newUid(), dicom.newUid()};
    if (o.multiFrame)
      writePlanes(ct, 0, ct.dims.z(), uids, o, tmp, 0);
    else
      for (int k = 0; k < ct.dims.z(); ++k) writePlanes(ct, k, 1, uids, o, tmp, k);
    if (fs::exists(target)) fs::remove(target);
    fs::rename(tmp, target);
  } catch (...) {
    std::error_code ignored;
    fs::remove_all(tmp, ignored);
    throw;
  }
}

void writeDicomLocalizer(const CtVolume& ct, const std::string& sliceFile,
                         const std::string& file) {
  DicomLibrary& dicom = dicomLibrary();
  std::vector<DicomField> ds;
  for (std::uint16_t e : {std::uint16_t(0x000d), std::uint16_t(0x000e), std::uint16_t(0x0052)}) {
    std::string uid;  // the slice's study, series and frame of reference
    throwModuleError(dicom.readText(sliceFile, 0x0020, e, &uid), sliceFile);
    ds.push_back(field(0x0020, e, uid, "UI"));
  }
  // Coronal: rows along i, columns down the volume (superior to inferior).
  CtVolume scout;
  scout.dims = Eigen::Vector3i(ct.dims.x(), ct.dims.z(), 1);
  scout.spacing = Eigen::Vector3d(ct.spacing.x(), ct.spacing.z(), 1);
  scout.direction << ct.direction.col(0), -ct.direction.col(2), ct.direction.col(1);
  scout.origin = ct.world(Eigen::Vector3d(0, 0.5 * (ct.dims.y() - 1), ct.dims.z() - 1));
  scout.hu.resize(std::size_t(scout.dims.x()) * scout.dims.y());
  for (int k = 0; k < ct.dims.z(); ++k)
    for (int i = 0; i < ct.dims.x(); ++i) {
      double sum = 0;
      for (int j = 0; j < ct.dims.y(); ++j) sum += ct.hu[std::size_t(ct.index(i, j, k))];
      scout.hu[std::size_t(ct.dims.z() - 1 - k) * ct.dims.x() + i] =
          std::int16_t(sum / ct.dims.y());
    }
  ds.push_back(field(0x0008, 0x0016, kCtImageStorage, "UI"));
  ds.push_back(field(0x0008, 0x0018, dicom.newUid(), "UI"));
  ds.push_back(field(0x0008, 0x0008, "ORIGINAL\\PRIMARY\\LOCALIZER", "CS"));
  ds.push_back(field(0x0008, 0x0060, "CT", "CS"));
  writeImage(scout, 0, 1, ds, DicomCodec::Raw, file);
}

namespace {

void writeObject(const std::string& file, const char* sopClass, const char* modality) {
  DicomLibrary& dicom = dicomLibrary();
  std::vector<DicomField> ds{field(0x0008, 0x0016, sopClass, "UI"),
                             field(0x0008, 0x0018, dicom.newUid(), "UI")};
  if (*modality) ds.push_back(field(0x0008, 0x0060, modality, "CS"));
  throwModuleError(dicom.writeObject(ds, file), file);
}

}  // namespace

void writeDicomDoseReport(const std::string& file) {
  writeObject(file, "1.2.840.10008.5.1.4.1.1.88.67", "SR");  // X-Ray Radiation Dose SR
}

void writeDicomDir(const std::string& file) {
  writeObject(file, "1.2.840.10008.1.3.10", "");  // Media Storage Directory
}

void writeDicomDirOf(const std::string& root) {
  throwModuleError(dicomLibrary().writeDicomDirOf(root), root);
}

void setDicomHeaderField(const std::string& file, std::uint16_t group, std::uint16_t element,
                         int value) {
  throwModuleError(dicomLibrary().rewriteField(file, group, element, value, ""), file);
}

void setDicomHeaderText(const std::string& file, std::uint16_t group, std::uint16_t element,
                        const std::string& value) {
  throwModuleError(dicomLibrary().rewriteField(file, group, element, std::nullopt, value), file);
}

}  // namespace endoguide
