#include "model/ct/ct_dicom_write.h"

#include <gdcmDICOMDIRGenerator.h>
#include <gdcmDirectory.h>
#include <gdcmImageChangeTransferSyntax.h>
#include <gdcmImageWriter.h>
#include <gdcmReader.h>
#include <gdcmTrace.h>
#include <gdcmUIDGenerator.h>
#include <gdcmUIDs.h>
#include <gdcmWriter.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cstdio>
#include <filesystem>

#include "model/base/error.h"

namespace endoguide {

namespace fs = std::filesystem;

namespace {

struct QuietGdcm {
  QuietGdcm() {
    gdcm::Trace::WarningOff();
    gdcm::Trace::ErrorOff();
    gdcm::Trace::DebugOff();
  }
};

void put(gdcm::DataSet& ds, std::uint16_t group, std::uint16_t element, std::string value,
         gdcm::VR vr) {
  if (value.size() % 2) value.push_back(vr == gdcm::VR::UI ? '\0' : ' ');
  gdcm::DataElement de(gdcm::Tag(group, element));
  de.SetVR(vr);
  de.SetByteValue(value.data(), std::uint32_t(value.size()));
  ds.Replace(de);
}

std::string text(const gdcm::DataSet& ds, std::uint16_t group, std::uint16_t element) {
  const gdcm::Tag t(group, element);
  if (!ds.FindDataElement(t) || !ds.GetDataElement(t).GetByteValue()) return "";
  const gdcm::ByteValue* v = ds.GetDataElement(t).GetByteValue();
  std::string s(v->GetPointer(), v->GetLength());
  while (!s.empty() && (s.back() == '\0' || s.back() == ' ')) s.pop_back();
  return s;
}

gdcm::TransferSyntax::TSType syntaxOf(DicomCodec c) {
  switch (c) {
    case DicomCodec::Jpeg2000:
      return gdcm::TransferSyntax::JPEG2000Lossless;
    case DicomCodec::JpegLossless:
      return gdcm::TransferSyntax::JPEGLosslessProcess14_1;
    case DicomCodec::JpegLs:
      return gdcm::TransferSyntax::JPEGLSLossless;
    case DicomCodec::Rle:
      return gdcm::TransferSyntax::RLELossless;
    case DicomCodec::Deflate:
      return gdcm::TransferSyntax::DeflatedExplicitVRLittleEndian;
    case DicomCodec::Raw:
      break;
  }
  return gdcm::TransferSyntax::ExplicitVRLittleEndian;
}

struct SeriesUids {
  std::string study, series, frame;
};

// An int16 image of `planes` planes of ct starting at plane k0.
void fillImage(gdcm::Image& image, const CtVolume& ct, int k0, int planes) {
  image.SetNumberOfDimensions(planes > 1 ? 3 : 2);
  image.SetDimension(0, unsigned(ct.dims.x()));
  image.SetDimension(1, unsigned(ct.dims.y()));
  if (planes > 1) image.SetDimension(2, unsigned(planes));
  image.SetSpacing(0, ct.spacing.x());
  image.SetSpacing(1, ct.spacing.y());
  image.SetSpacing(2, ct.spacing.z());
  const Eigen::Vector3d o = ct.world(Eigen::Vector3d(0, 0, k0));
  // One by one: SetOrigin(double[3]) keeps only NumberOfDimensions values.
  for (unsigned a = 0; a < 3; ++a) image.SetOrigin(a, o[a]);
  const double cosines[6] = {ct.direction(0, 0), ct.direction(1, 0), ct.direction(2, 0),
                             ct.direction(0, 1), ct.direction(1, 1), ct.direction(2, 1)};
  image.SetDirectionCosines(cosines);
  image.SetPixelFormat(gdcm::PixelFormat::INT16);
  image.SetPhotometricInterpretation(gdcm::PhotometricInterpretation::MONOCHROME2);
  image.SetTransferSyntax(gdcm::TransferSyntax::ExplicitVRLittleEndian);
  image.SetSlope(1);
  image.SetIntercept(0);
  const std::size_t n = std::size_t(ct.dims.x()) * ct.dims.y() * std::size_t(planes);
  gdcm::DataElement pixels(gdcm::Tag(0x7fe0, 0x0010));
  pixels.SetByteValue(reinterpret_cast<const char*>(ct.hu.data() + n / planes * std::size_t(k0)),
                      std::uint32_t(2 * n));
  image.SetDataElement(pixels);
}

void writeImage(gdcm::ImageWriter& writer, DicomCodec codec, const fs::path& file) {
  if (codec != DicomCodec::Raw && codec != DicomCodec::Deflate) {
    gdcm::ImageChangeTransferSyntax change;
    change.SetTransferSyntax(syntaxOf(codec));
    change.SetInput(writer.GetImage());
    if (!change.Change()) throw inputError(file.string(), 0, "cannot compress the DICOM image");
    writer.SetImage(change.GetOutput());
  } else if (codec == DicomCodec::Deflate) {
    writer.GetImage().SetTransferSyntax(syntaxOf(codec));
  }
  writer.SetFileName(file.c_str());
  if (!writer.Write()) throw inputError(file.string(), 0, "cannot write DICOM file");
}

void writePlanes(const CtVolume& ct, int k0, int planes, const SeriesUids& uids,
                 const DicomWriteOptions& o, const fs::path& dir, int index) {
  gdcm::UIDGenerator uid;
  gdcm::ImageWriter writer;
  fillImage(writer.GetImage(), ct, k0, planes);
  gdcm::DataSet& ds = writer.GetFile().GetDataSet();
  const std::string instance = uid.Generate();
  put(ds, 0x0008, 0x0016,
      gdcm::UIDs::GetUIDString(planes > 1 ? gdcm::UIDs::EnhancedCTImageStorage
                                          : gdcm::UIDs::CTImageStorage),
      gdcm::VR::UI);
  put(ds, 0x0008, 0x0018, instance, gdcm::VR::UI);
  put(ds, 0x0008, 0x0008, "ORIGINAL\\PRIMARY\\AXIAL", gdcm::VR::CS);
  put(ds, 0x0008, 0x0060, "CT", gdcm::VR::CS);
  put(ds, 0x0010, 0x0010, "Synthetic^CT", gdcm::VR::PN);
  const CtMetadata& m = ct.metadata;
  put(ds, 0x0010, 0x0020, m.patientId.empty() ? "endoguide" : m.patientId, gdcm::VR::LO);
  if (!m.studyId.empty()) put(ds, 0x0020, 0x0010, m.studyId, gdcm::VR::SH);
  if (!m.studyDate.empty()) {  // DA: YYYYMMDD
    std::string date = m.studyDate;
    date.erase(std::remove(date.begin(), date.end(), '-'), date.end());
    put(ds, 0x0008, 0x0020, date, gdcm::VR::DA);
  }
  if (!m.contrast.empty()) put(ds, 0x0018, 0x0010, m.contrast, gdcm::VR::LO);
  put(ds, 0x0020, 0x000d, uids.study, gdcm::VR::UI);
  put(ds, 0x0020, 0x000e, o.blankSeriesUid ? "" : uids.series, gdcm::VR::UI);
  put(ds, 0x0020, 0x0052, uids.frame, gdcm::VR::UI);
  put(ds, 0x0020, 0x0013, std::to_string(index + 1), gdcm::VR::IS);
  char thickness[32];
  std::snprintf(thickness, sizeof thickness, "%.6g", m.sliceThicknessMm.value_or(ct.spacing.z()));
  put(ds, 0x0018, 0x0050, thickness, gdcm::VR::DS);
  char name[40];
  if (o.namesFileId)
    std::snprintf(name, sizeof name, "IM%06d", index + 1);
  else
    std::snprintf(name, sizeof name, "slice_%04d.dcm", index);
  writeImage(writer, o.codec, dir / (o.namesByUid ? instance : std::string(name)));
}

}  // namespace

void writeDicomSeries(const CtVolume& ct, const std::string& directory,
                      const DicomWriteOptions& o) {
  QuietGdcm quiet;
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
    gdcm::UIDGenerator uid;
    const SeriesUids uids{uid.Generate(), uid.Generate(), uid.Generate()};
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
  QuietGdcm quiet;
  gdcm::Reader reader;
  reader.SetFileName(sliceFile.c_str());
  if (!reader.Read()) throw inputError(sliceFile, 0, "cannot read DICOM file");
  const gdcm::DataSet& slice = reader.GetFile().GetDataSet();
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
  gdcm::ImageWriter writer;
  fillImage(writer.GetImage(), scout, 0, 1);
  gdcm::DataSet& ds = writer.GetFile().GetDataSet();
  gdcm::UIDGenerator uid;
  put(ds, 0x0008, 0x0016, gdcm::UIDs::GetUIDString(gdcm::UIDs::CTImageStorage), gdcm::VR::UI);
  put(ds, 0x0008, 0x0018, uid.Generate(), gdcm::VR::UI);
  put(ds, 0x0008, 0x0008, "ORIGINAL\\PRIMARY\\LOCALIZER", gdcm::VR::CS);
  put(ds, 0x0008, 0x0060, "CT", gdcm::VR::CS);
  for (std::uint16_t e : {std::uint16_t(0x000d), std::uint16_t(0x000e), std::uint16_t(0x0052)})
    put(ds, 0x0020, e, text(slice, 0x0020, e), gdcm::VR::UI);
  writeImage(writer, DicomCodec::Raw, file);
}

namespace {

void writeObject(const std::string& file, const char* sopClass, const char* modality) {
  QuietGdcm quiet;
  gdcm::Writer writer;
  gdcm::DataSet& ds = writer.GetFile().GetDataSet();
  gdcm::UIDGenerator uid;
  put(ds, 0x0008, 0x0016, sopClass, gdcm::VR::UI);
  put(ds, 0x0008, 0x0018, uid.Generate(), gdcm::VR::UI);
  if (*modality) put(ds, 0x0008, 0x0060, modality, gdcm::VR::CS);
  writer.GetFile().GetHeader().SetDataSetTransferSyntax(
      gdcm::TransferSyntax::ExplicitVRLittleEndian);
  writer.SetFileName(file.c_str());
  if (!writer.Write()) throw inputError(file, 0, "cannot write DICOM file");
}

}  // namespace

void writeDicomDoseReport(const std::string& file) {
  writeObject(file, "1.2.840.10008.5.1.4.1.1.88.67", "SR");  // X-Ray Radiation Dose SR
}

void writeDicomDir(const std::string& file) {
  writeObject(file, "1.2.840.10008.1.3.10", "");  // Media Storage Directory
}

void writeDicomDirOf(const std::string& root) {
  QuietGdcm quiet;
  gdcm::Directory files;
  files.Load(root, true);
  gdcm::DICOMDIRGenerator generator;
  generator.SetFilenames(files.GetFilenames());
  generator.SetRootDirectory(root);
  generator.SetDescriptor("ENDOGUIDE");
  if (!generator.Generate()) throw inputError(root, 0, "cannot make a DICOMDIR of these files");
  gdcm::Writer writer;
  writer.SetFile(generator.GetFile());
  const std::string file = (fs::path(root) / "DICOMDIR").string();
  writer.SetFileName(file.c_str());
  if (!writer.Write()) throw inputError(file, 0, "cannot write DICOM file");
}

namespace {

// Rewrites `file` with `change` applied to the data element (group, element).
template <typename Change>
void rewriteField(const std::string& file, std::uint16_t group, std::uint16_t element,
                  Change change) {
  QuietGdcm quiet;
  gdcm::Reader reader;
  reader.SetFileName(file.c_str());
  if (!reader.Read()) throw inputError(file, 0, "cannot read DICOM file");
  gdcm::DataSet& ds = reader.GetFile().GetDataSet();
  const gdcm::Tag tag(group, element);
  if (!ds.FindDataElement(tag)) throw inputError(file, 0, "no such DICOM field");
  change(ds, ds.GetDataElement(tag));
  gdcm::Writer writer;
  writer.SetFile(reader.GetFile());
  writer.SetFileName(file.c_str());
  if (!writer.Write()) throw inputError(file, 0, "cannot write DICOM file");
}

}  // namespace

void setDicomHeaderField(const std::string& file, std::uint16_t group, std::uint16_t element,
                         int value) {
  rewriteField(file, group, element, [&](gdcm::DataSet& ds, gdcm::DataElement de) {
    if (de.GetVR() == gdcm::VR::US) {
      const std::uint16_t v = std::uint16_t(value);
      de.SetByteValue(reinterpret_cast<const char*>(&v), 2);
      ds.Replace(de);
    } else {
      put(ds, group, element, std::to_string(value), de.GetVR());
    }
  });
}

void setDicomHeaderText(const std::string& file, std::uint16_t group, std::uint16_t element,
                        const std::string& value) {
  rewriteField(file, group, element, [&](gdcm::DataSet& ds, const gdcm::DataElement& de) {
    put(ds, group, element, value, de.GetVR());
  });
}

}  // namespace endoguide
