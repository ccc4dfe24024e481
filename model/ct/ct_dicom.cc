#include "model/ct/ct_dicom.h"

#include <gdcmAttribute.h>
#include <gdcmDirectory.h>
#include <gdcmIPPSorter.h>
#include <gdcmImageReader.h>
#include <gdcmImageWriter.h>
#include <gdcmScanner.h>
#include <gdcmTrace.h>
#include <gdcmUIDGenerator.h>
#include <gdcmUIDs.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>

#include "model/base/error.h"

namespace endoguide {

namespace fs = std::filesystem;

namespace {

const gdcm::Tag kSeriesUid(0x0020, 0x000e), kPixelSpacing(0x0028, 0x0030),
    kPosition(0x0020, 0x0032);

// GDCM reports problems on std::cerr unless told not to.
struct QuietGdcm {
  QuietGdcm() {
    gdcm::Trace::WarningOff();
    gdcm::Trace::ErrorOff();
    gdcm::Trace::DebugOff();
  }
};

template <typename T>
void appendHu(const char* raw, std::size_t n, double slope, double intercept, std::int16_t* out) {
  const T* v = reinterpret_cast<const T*>(raw);
  for (std::size_t i = 0; i < n; ++i)
    out[i] =
        std::int16_t(std::clamp(std::round(slope * double(v[i]) + intercept), -32768.0, 32767.0));
}

// Fills slice k of ct from one file; the first slice fixes the geometry.
void readSlice(const std::string& file, int k, CtVolume& ct) {
  gdcm::ImageReader reader;
  reader.SetFileName(file.c_str());
  if (!reader.Read()) throw inputError(file, 0, "corrupt or unreadable DICOM image");
  const gdcm::Image& image = reader.GetImage();
  const unsigned* d = image.GetDimensions();
  if (image.GetNumberOfDimensions() == 3 && d[2] > 1)
    throw inputError(file, 0,
                     "multi-frame DICOM images are not supported (need one slice per file)");
  if (image.GetPixelFormat().GetSamplesPerPixel() != 1)
    throw inputError(file, 0, "not a grey-level CT image");
  if (k == 0) {
    ct.dims.x() = int(d[0]);
    ct.dims.y() = int(d[1]);
    ct.hu.assign(std::size_t(ct.voxels()), 0);
  } else if (int(d[0]) != ct.dims.x() || int(d[1]) != ct.dims.y()) {
    throw inputError(file, 0, "slice size differs from the series' first slice");
  }
  std::vector<char> buffer(image.GetBufferLength());
  if (!image.GetBuffer(buffer.data())) throw inputError(file, 0, "corrupt or truncated pixel data");
  const std::size_t n = std::size_t(d[0]) * d[1];
  // GDCM reads a file cut short without complaint: check what arrived.
  const gdcm::ByteValue* raw = image.GetDataElement().GetByteValue();
  const std::size_t expected = n * image.GetPixelFormat().GetPixelSize();
  if (buffer.size() < expected || (raw && raw->GetLength() < expected) ||
      (raw && fs::file_size(file) < raw->GetLength()))
    throw inputError(file, 0, "truncated pixel data");
  std::int16_t* out = ct.hu.data() + std::size_t(k) * n;
  const double slope = image.GetSlope(), intercept = image.GetIntercept();
  switch (image.GetPixelFormat().GetScalarType()) {
    case gdcm::PixelFormat::INT16:
      appendHu<std::int16_t>(buffer.data(), n, slope, intercept, out);
      break;
    case gdcm::PixelFormat::UINT16:
      appendHu<std::uint16_t>(buffer.data(), n, slope, intercept, out);
      break;
    case gdcm::PixelFormat::INT8:
      appendHu<std::int8_t>(buffer.data(), n, slope, intercept, out);
      break;
    case gdcm::PixelFormat::UINT8:
      appendHu<std::uint8_t>(buffer.data(), n, slope, intercept, out);
      break;
    case gdcm::PixelFormat::INT32:
      appendHu<std::int32_t>(buffer.data(), n, slope, intercept, out);
      break;
    case gdcm::PixelFormat::UINT32:
      appendHu<std::uint32_t>(buffer.data(), n, slope, intercept, out);
      break;
    default:
      throw inputError(file, 0, "unsupported DICOM pixel format");
  }
  if (k == 0) {
    const gdcm::DataSet& ds = reader.GetFile().GetDataSet();
    if (!ds.FindDataElement(kPixelSpacing))
      throw inputError(file, 0, "missing voxel spacing (PixelSpacing)");
    if (!ds.FindDataElement(kPosition)) throw inputError(file, 0, "missing ImagePositionPatient");
    const double* s = image.GetSpacing();
    const double* o = image.GetOrigin();
    const double* c = image.GetDirectionCosines();
    ct.spacing.x() = s[0];
    ct.spacing.y() = s[1];
    ct.origin = Eigen::Vector3d(o[0], o[1], o[2]);
    const Eigen::Vector3d row(c[0], c[1], c[2]), col(c[3], c[4], c[5]);
    ct.direction << row, col, row.cross(col);
  }
}

}  // namespace

CtVolume readDicomSeries(const std::string& directory) {
  QuietGdcm quiet;
  gdcm::Directory dir;
  dir.Load(directory, false);
  gdcm::Scanner scanner;
  scanner.AddTag(kSeriesUid);
  if (!scanner.Scan(dir.GetFilenames()))
    throw inputError(directory, 0, "cannot scan the DICOM directory");
  std::map<std::string, std::vector<std::string>> series;
  // Files without a series UID (DICOMDIR, reports) are not slices.
  for (const std::string& f : dir.GetFilenames())
    if (scanner.IsKey(f.c_str())) {
      const char* uid = scanner.GetValue(f.c_str(), kSeriesUid);
      if (uid && *uid) series[uid].push_back(f);
    }
  if (series.empty()) throw inputError(directory, 0, "no DICOM files in the directory");
  if (series.size() > 1) {
    std::string list;
    for (const auto& [uid, files] : series)
      list += (list.empty() ? "" : ", ") + uid + " (" + std::to_string(files.size()) + " files)";
    throw inputError(directory, 0,
                     "mixed DICOM series, " + std::to_string(series.size()) + " series: " + list +
                         "; give a directory with one series");
  }
  std::vector<std::string> files = series.begin()->second;
  if (files.size() < 2) throw inputError(directory, 0, "not a CT volume: a single 2D DICOM slice");
  gdcm::IPPSorter sorter;
  sorter.SetComputeZSpacing(true);
  sorter.SetZSpacingTolerance(1e-3);
  if (!sorter.Sort(files))
    throw inputError(directory, 0,
                     "cannot stack the slices (missing ImagePositionPatient/Orientation, or slices "
                     "not evenly spaced)");
  files = sorter.GetFilenames();
  CtVolume ct;
  ct.source = directory;
  ct.dims.z() = int(files.size());
  for (int k = 0; k < int(files.size()); ++k) readSlice(files[std::size_t(k)], k, ct);
  ct.spacing.z() = sorter.GetZSpacing();
  if (!(ct.spacing.z() > 0))
    throw inputError(directory, 0, "missing slice spacing (slices at one position)");
  return ct;
}

namespace {

void put(gdcm::DataSet& ds, std::uint16_t group, std::uint16_t element, std::string value,
         gdcm::VR vr) {
  if (value.size() % 2) value.push_back(vr == gdcm::VR::UI ? '\0' : ' ');
  gdcm::DataElement de(gdcm::Tag(group, element));
  de.SetVR(vr);
  de.SetByteValue(value.data(), std::uint32_t(value.size()));
  ds.Replace(de);
}

void writeSlice(const CtVolume& ct, int k, const std::string& study, const std::string& series,
                const std::string& frame, const fs::path& file) {
  gdcm::UIDGenerator uid;
  gdcm::ImageWriter writer;
  gdcm::Image& image = writer.GetImage();
  image.SetNumberOfDimensions(2);
  image.SetDimension(0, unsigned(ct.dims.x()));
  image.SetDimension(1, unsigned(ct.dims.y()));
  image.SetSpacing(0, ct.spacing.x());
  image.SetSpacing(1, ct.spacing.y());
  image.SetSpacing(2, ct.spacing.z());
  const Eigen::Vector3d o = ct.world(Eigen::Vector3d(0, 0, k));
  // One by one: SetOrigin(double[3]) keeps only NumberOfDimensions (2) values.
  for (unsigned a = 0; a < 3; ++a) image.SetOrigin(a, o[a]);
  const double cosines[6] = {ct.direction(0, 0), ct.direction(1, 0), ct.direction(2, 0),
                             ct.direction(0, 1), ct.direction(1, 1), ct.direction(2, 1)};
  image.SetDirectionCosines(cosines);
  image.SetPixelFormat(gdcm::PixelFormat::INT16);
  image.SetPhotometricInterpretation(gdcm::PhotometricInterpretation::MONOCHROME2);
  image.SetTransferSyntax(gdcm::TransferSyntax::ExplicitVRLittleEndian);
  image.SetSlope(1);
  image.SetIntercept(0);
  const std::size_t n = std::size_t(ct.dims.x()) * ct.dims.y();
  gdcm::DataElement pixels(gdcm::Tag(0x7fe0, 0x0010));
  pixels.SetByteValue(reinterpret_cast<const char*>(ct.hu.data() + n * std::size_t(k)),
                      std::uint32_t(2 * n));
  image.SetDataElement(pixels);
  gdcm::DataSet& ds = writer.GetFile().GetDataSet();
  put(ds, 0x0008, 0x0016, gdcm::UIDs::GetUIDString(gdcm::UIDs::CTImageStorage), gdcm::VR::UI);
  put(ds, 0x0008, 0x0018, uid.Generate(), gdcm::VR::UI);
  put(ds, 0x0008, 0x0060, "CT", gdcm::VR::CS);
  put(ds, 0x0010, 0x0010, "Synthetic^CT", gdcm::VR::PN);
  put(ds, 0x0010, 0x0020, "endoguide", gdcm::VR::LO);
  put(ds, 0x0020, 0x000d, study, gdcm::VR::UI);
  put(ds, 0x0020, 0x000e, series, gdcm::VR::UI);
  put(ds, 0x0020, 0x0052, frame, gdcm::VR::UI);
  put(ds, 0x0020, 0x0013, std::to_string(k + 1), gdcm::VR::IS);
  char thickness[32];
  std::snprintf(thickness, sizeof thickness, "%.6g", ct.spacing.z());
  put(ds, 0x0018, 0x0050, thickness, gdcm::VR::DS);
  writer.SetFileName(file.c_str());
  if (!writer.Write()) throw inputError(file.string(), 0, "cannot write DICOM file");
}

}  // namespace

void writeDicomSeries(const CtVolume& ct, const std::string& directory) {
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
    const std::string study = uid.Generate(), series = uid.Generate(), frame = uid.Generate();
    for (int k = 0; k < ct.dims.z(); ++k) {
      char file[32];
      std::snprintf(file, sizeof file, "slice_%04d.dcm", k);
      writeSlice(ct, k, study, series, frame, tmp / file);
    }
    if (fs::exists(target)) fs::remove(target);
    fs::rename(tmp, target);
  } catch (...) {
    std::error_code ignored;
    fs::remove_all(tmp, ignored);
    throw;
  }
}

}  // namespace endoguide
