#include "model/ct/ct_dicom.h"

// GDCM itself is in libendoguide_dicom.so, loaded with the first DICOM read
// (model/ct/dicom/dicom_library.h): here are the decisions and the messages.
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <sstream>
#include <stdexcept>
#include <unordered_map>

#include "model/base/error.h"
#include "model/base/parallel_tasks.h"
#include "model/base/resource_limits.h"
#include "model/ct/ct_header_limits.h"
#include "model/ct/dicom/dicom_library.h"
#include "model/ct/dicom_preflight.h"

namespace endoguide {

namespace fs = std::filesystem;

DicomLibrary& dicomLibrary() {
  using Factory = DicomLibrary* (*)();
  static DicomLibrary* const library =
      reinterpret_cast<Factory>(moduleSymbol(kDicomModule, kDicomFactory))();
  return *library;
}

namespace {

// A data element's tag, as GDCM's scanner is asked for it.
struct Tag {
  constexpr Tag(std::uint16_t g, std::uint16_t e) : group(g), element(e) {}
  std::uint16_t group, element;
  std::uint16_t GetGroup() const { return group; }
  std::uint16_t GetElement() const { return element; }
  std::uint32_t key() const { return dicomTag(group, element); }
};

const Tag kSopClass(0x0008, 0x0016), kImageType(0x0008, 0x0008), kStudyUid(0x0020, 0x000d),
    kSeriesUid(0x0020, 0x000e), kFrameUid(0x0020, 0x0052), kOrientation(0x0020, 0x0037),
    kPosition(0x0020, 0x0032), kPixelSpacing(0x0028, 0x0030), kRows(0x0028, 0x0010),
    kColumns(0x0028, 0x0011), kFrames(0x0028, 0x0008), kBitsAllocated(0x0028, 0x0100),
    kPatientId(0x0010, 0x0020), kStudyId(0x0020, 0x0010), kStudyDate(0x0008, 0x0020),
    kSliceThickness(0x0018, 0x0050), kContrast(0x0018, 0x0010), kIntercept(0x0028, 0x1052),
    kSlope(0x0028, 0x1053);
constexpr int kMinSlices = 8;  // a stack with fewer is not a CT volume (checkCtVolume)

const Tag kScannedTags[] = {kSopClass,       kImageType,     kStudyUid,     kSeriesUid, kFrameUid,
                            kOrientation,    kPosition,      kPixelSpacing, kRows,      kColumns,
                            kFrames,         kBitsAllocated, kPatientId,    kStudyId,   kStudyDate,
                            kSliceThickness, kContrast,      kSlope,        kIntercept};

// What GDCM's scanner read of the files (DicomLibrary::scan), asked as
// gdcm::Scanner is: GetValue is nullptr for a tag the file does not have.
class Scanner {
 public:
  Scanner(const std::vector<std::string>& files, const std::string& directory) {
    std::vector<std::uint32_t> tags;
    for (const Tag& t : kScannedTags) {
      column_[t.key()] = tags.size();
      tags.push_back(t.key());
    }
    throwModuleError(dicomLibrary().scan(files, tags, &scan_), directory);
    for (std::size_t i = 0; i < files.size(); ++i) row_[files[i]] = i;
  }
  bool IsKey(const char* file) const {
    const auto r = row_.find(file);
    return r != row_.end() && scan_.readable[r->second];
  }
  const char* GetValue(const char* file, const Tag& tag) const {
    const auto r = row_.find(file);
    if (r == row_.end() || !scan_.readable[r->second]) return nullptr;
    const std::optional<std::string>& v = scan_.values[r->second][column_.at(tag.key())];
    return v ? v->c_str() : nullptr;
  }

 private:
  DicomScan scan_;
  std::unordered_map<std::string, std::size_t> row_;
  std::unordered_map<std::uint32_t, std::size_t> column_;
};

std::vector<double> numbers(const char* text) {
  std::vector<double> v;
  if (!text) return v;
  std::string s(text);
  std::replace(s.begin(), s.end(), '\\', ' ');
  std::istringstream in(s);
  for (double x; in >> x;) v.push_back(x);
  return v;
}

std::string trimmed(const char* text) {
  std::string s = text ? text : "";
  while (!s.empty() && (s.back() == ' ' || s.back() == '\0')) s.pop_back();
  return s;
}

// One image file as the scanner saw it.
struct DicomImage {
  std::string file;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // ImagePositionPatient, mm
  Eigen::Vector3d row, col;                            // ImageOrientationPatient
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();     // spacing between columns, rows, mm
  int rows = 0, columns = 0, frames = 1;
  std::string key;  // the stack it belongs to
};

// InputError naming the file, the field, its tag and its text.
[[noreturn]] void badField(const Scanner& s, const std::string& f, const Tag& tag,
                           const char* field, const char* why) {
  char text[300];
  std::snprintf(text, sizeof text, "%s (%04x,%04x) '%s': %s", field, tag.GetGroup(),
                tag.GetElement(), trimmed(s.GetValue(f.c_str(), tag)).substr(0, 80).c_str(), why);
  throw inputError(f, 0, text);
}

bool allFinite(const std::vector<double>& v) {
  return std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); });
}

// Why a file is not a slice of a CT stack ("" if it is one).
std::string skipReason(const Scanner& s, const std::string& f) {
  const char* name = f.c_str();
  const std::string sop = trimmed(s.GetValue(name, kSopClass));
  if (trimmed(s.GetValue(name, kImageType)).find("LOCALIZER") != std::string::npos)
    return "localizer";
  if (sop == "1.2.840.10008.5.1.4.1.1.7") return "secondary capture";  // dose screens
  if (!s.GetValue(name, kRows) || !s.GetValue(name, kColumns)) return "not an image";
  if (numbers(s.GetValue(name, kFrames)).size() == 1 && numbers(s.GetValue(name, kFrames))[0] > 1)
    return "";  // multi-frame (Enhanced CT): geometry in functional groups
  if (numbers(s.GetValue(name, kOrientation)).size() != 6) return "no orientation";
  if (!s.GetValue(name, kPosition)) return "no position";
  if (numbers(s.GetValue(name, kPosition)).size() != 3)  // there, but not numbers: a lie
    badField(s, f, kPosition, "ImagePositionPatient", "not three finite numbers");
  return "";
}

// A header number in [lo, hi], checked before it sizes anything; InputError
// naming the file, the field and the value otherwise.
int boundedField(const Scanner& s, const std::string& f, const Tag& tag, const char* field,
                 double lo, double hi, double absent) {
  const std::vector<double> v = numbers(s.GetValue(f.c_str(), tag));
  const double x = v.empty() ? absent : v[0];
  char text[200];
  if (v.size() > 1 || !(x >= lo && x <= hi)) {
    std::snprintf(text, sizeof text, "%s (%04x,%04x) %s: not in [%g, %g]", field, tag.GetGroup(),
                  tag.GetElement(), trimmed(s.GetValue(f.c_str(), tag)).c_str(), lo, hi);
    throw inputError(f, 0, text);
  }
  return int(x);
}

// A slice's geometry and HU scaling as numbers that can be trusted: a NaN
// position sorts anywhere, a zero orientation makes every slice "the same
// position", a slope of 1e300 saturates every voxel (held-out files, session 8).
void checkGeometry(const Scanner& s, const std::string& f, const std::vector<double>& o,
                   const DicomImage& im) {
  const Eigen::Vector3d row(o[0], o[1], o[2]), col(o[3], o[4], o[5]);
  if (!allFinite(o) || std::abs(row.norm() - 1) > 0.01 || std::abs(col.norm() - 1) > 0.01 ||
      std::abs(row.dot(col)) > 0.01)
    badField(s, f, kOrientation, "ImageOrientationPatient", "not two orthogonal unit vectors");
  if (!im.position.allFinite())
    badField(s, f, kPosition, "ImagePositionPatient", "not three finite numbers");
  if (s.GetValue(f.c_str(), kPixelSpacing) &&
      !(im.pixel.allFinite() && im.pixel.minCoeff() > 0 && im.pixel.maxCoeff() <= 100))
    badField(s, f, kPixelSpacing, "PixelSpacing", "not two spacings in (0, 100] mm");
  const std::vector<double> slope = numbers(s.GetValue(f.c_str(), kSlope));
  if (!slope.empty() && !(slope.size() == 1 && slope[0] > 0 && slope[0] <= 1000))
    badField(s, f, kSlope, "RescaleSlope", "not a slope in (0, 1000] (HU per stored unit)");
  const std::vector<double> intercept = numbers(s.GetValue(f.c_str(), kIntercept));
  if (!intercept.empty() && !(intercept.size() == 1 && std::abs(intercept[0]) <= 32768))
    badField(s, f, kIntercept, "RescaleIntercept", "not an intercept in [-32768, 32768] HU");
}

DicomImage describe(const Scanner& s, const std::string& f) {
  const char* name = f.c_str();
  DicomImage im;
  im.file = f;
  im.rows = boundedField(s, f, kRows, "Rows", 1, kMaxDicomMatrix, 0);
  im.columns = boundedField(s, f, kColumns, "Columns", 1, kMaxDicomMatrix, 0);
  im.frames = boundedField(s, f, kFrames, "NumberOfFrames", 1, kMaxDicomFrames, 1);
  const int bits = boundedField(s, f, kBitsAllocated, "BitsAllocated", 8, 32, 0);
  if (bits != 8 && bits != 16 && bits != 32)
    throw inputError(f, 0,
                     "BitsAllocated (0028,0100) " + std::to_string(bits) + ": not 8, 16 or 32");
  std::vector<double> o = numbers(s.GetValue(name, kOrientation));
  const auto p = numbers(s.GetValue(name, kPosition));
  if (p.size() == 3) im.position = Eigen::Vector3d(p[0], p[1], p[2]);
  const auto ps = numbers(s.GetValue(name, kPixelSpacing));
  if (ps.size() == 2) im.pixel = Eigen::Vector2d(ps[1], ps[0]);  // DICOM: row spacing first
  if (im.frames > 1) {  // Enhanced CT: GDCM reads the functional groups
    const DicomImageData image = dicomLibrary().readImage(f, false, 0, 0, 0);
    throwModuleError(image.error, f);
    if (!image.read) throw inputError(f, 0, "corrupt or unreadable DICOM image");
    o.assign(image.cosines.begin(), image.cosines.end());
    im.pixel = Eigen::Vector2d(image.spacing[0], image.spacing[1]);
    im.position = Eigen::Vector3d(image.origin[0], image.origin[1], image.origin[2]);
  }
  if (o.size() != 6) throw inputError(f, 0, "missing ImageOrientationPatient");
  checkGeometry(s, f, o, im);
  im.row = Eigen::Vector3d(o[0], o[1], o[2]).normalized();
  im.col = Eigen::Vector3d(o[3], o[4], o[5]).normalized();
  // Anonymizers blank the Series UID: a stack is also one study, frame of
  // reference, orientation, pixel spacing and matrix size.
  char geometry[160];
  std::snprintf(geometry, sizeof geometry, "%.4f %.4f %.4f %.4f %.4f %.4f | %.4f %.4f | %dx%d",
                o[0], o[1], o[2], o[3], o[4], o[5], im.pixel.x(), im.pixel.y(), im.columns,
                im.rows);
  im.key = trimmed(s.GetValue(name, kSeriesUid)) + " | " + trimmed(s.GetValue(name, kStudyUid)) +
           " | " + trimmed(s.GetValue(name, kFrameUid)) + " | " + geometry +
           (im.frames > 1 ? " | " + f : "");
  return im;
}

template <typename T>
void toHu(const char* raw, std::size_t n, double slope, double intercept, std::int16_t* out) {
  const T* v = reinterpret_cast<const T*>(raw);
  for (std::size_t i = 0; i < n; ++i)
    out[i] =
        std::int16_t(std::clamp(std::round(slope * double(v[i]) + intercept), -32768.0, 32767.0));
}

// The pixels of one file (all its frames) in HU; `frames` x rows x columns.
// `image` keeps what GDCM read (origin, spacing, frame positions).
std::vector<std::int16_t> readPixels(const std::string& file, int columns, int rows, int frames,
                                     DicomImageData& image) {
  image = dicomLibrary().readImage(file, true, unsigned(columns), unsigned(rows), unsigned(frames));
  throwModuleError(image.error, file);
  if (!image.read) throw inputError(file, 0, "corrupt or unreadable DICOM image");
  const std::array<unsigned, 3>& d = image.dims;
  if (image.samplesPerPixel != 1) throw inputError(file, 0, "not a grey-level CT image");
  if (int(d[0]) != columns || int(d[1]) != rows || int(d[2]) != frames)
    throw inputError(file, 0, "image size differs from its header");
  if (!image.bufferRead) throw inputError(file, 0, "corrupt or truncated pixel data");
  const std::vector<char>& buffer = image.buffer;
  const std::size_t n = std::size_t(d[0]) * d[1] * d[2];
  // GDCM reads a file cut short without complaint: check what arrived
  // (a deflated file is smaller than its pixels).
  const bool raw = image.rawLength >= 0;
  const std::size_t rawLength = std::size_t(std::max<std::int64_t>(image.rawLength, 0));
  const std::size_t expected = n * std::size_t(image.pixelSize);
  if (buffer.size() < expected || (raw && rawLength < expected) ||
      (raw && !image.deflated && fs::file_size(file) < rawLength))
    throw inputError(file, 0, "truncated pixel data");
  std::vector<std::int16_t> out(n);
  const double slope = image.slope, intercept = image.intercept;
  switch (image.scalar) {
    case DicomImageData::kInt16:
      toHu<std::int16_t>(buffer.data(), n, slope, intercept, out.data());
      break;
    case DicomImageData::kUint16:
      toHu<std::uint16_t>(buffer.data(), n, slope, intercept, out.data());
      break;
    case DicomImageData::kInt8:
      toHu<std::int8_t>(buffer.data(), n, slope, intercept, out.data());
      break;
    case DicomImageData::kUint8:
      toHu<std::uint8_t>(buffer.data(), n, slope, intercept, out.data());
      break;
    case DicomImageData::kInt32:
      toHu<std::int32_t>(buffer.data(), n, slope, intercept, out.data());
      break;
    case DicomImageData::kUint32:
      toHu<std::uint32_t>(buffer.data(), n, slope, intercept, out.data());
      break;
    default:
      throw inputError(file, 0, "unsupported DICOM pixel format");
  }
  image.buffer = {};
  return out;
}

// Slices (one plane each) of a stack: position and pixels.
struct Stack {
  Eigen::Vector3d row, col, normal;
  Eigen::Vector2d pixel;
  int columns = 0, rows = 0;
  std::vector<Eigen::Vector3d> positions;         // (n) sorted along the normal
  std::vector<std::vector<std::int16_t>> pixels;  // (n) columns x rows, HU
};

// Linear interpolation along the normal between the two nearest slices,
// bilinear within each (slices may be shifted in-plane: gantry tilt);
// -1024 HU outside the slices.
CtVolume resampleStack(const Stack& s, double dz, const std::string& source) {
  const Eigen::Vector3d p0 = s.positions.front();
  std::vector<double> h;
  Eigen::Vector2d lo(0, 0), hi(s.columns - 1, s.rows - 1);
  for (const auto& p : s.positions) {
    h.push_back((p - p0).dot(s.normal));
    const Eigen::Vector2d shift((p - p0).dot(s.row) / s.pixel.x(),
                                (p - p0).dot(s.col) / s.pixel.y());
    lo = lo.cwiseMin(shift), hi = hi.cwiseMax(shift + Eigen::Vector2d(s.columns - 1, s.rows - 1));
  }
  const Eigen::Vector2i first = lo.array().floor().cast<int>();
  CtVolume ct;
  ct.source = source;
  ct.dims = Eigen::Vector3i(int(std::floor(hi.x())) - first.x() + 1,
                            int(std::floor(hi.y())) - first.y() + 1,
                            int(std::floor(h.back() / dz + 1e-6)) + 1);
  ct.spacing = Eigen::Vector3d(s.pixel.x(), s.pixel.y(), dz);
  ct.direction << s.row, s.col, s.normal;
  ct.origin = p0 + first.x() * s.pixel.x() * s.row + first.y() * s.pixel.y() * s.col;
  ct.hu.assign(std::size_t(ct.voxels()), -1024);
  auto sample = [&](int slice, const Eigen::Vector3d& w) {
    const Eigen::Vector3d d = w - s.positions[std::size_t(slice)];
    const double u = d.dot(s.row) / s.pixel.x(), v = d.dot(s.col) / s.pixel.y();
    const double eps = 1e-6;
    if (u < -eps || v < -eps || u > s.columns - 1 + eps || v > s.rows - 1 + eps) return -1024.0;
    const int i = std::clamp(int(std::floor(u)), 0, s.columns - 2);
    const int j = std::clamp(int(std::floor(v)), 0, s.rows - 2);
    const double fu = u - i, fv = v - j;
    const std::int16_t* p = s.pixels[std::size_t(slice)].data() + std::size_t(j) * s.columns + i;
    return (1 - fv) * ((1 - fu) * p[0] + fu * p[1]) +
           fv * ((1 - fu) * p[s.columns] + fu * p[s.columns + 1]);
  };
  parallelTasks(ct.dims.z(), 0, [&](int k, int) {
    const double z = k * dz;
    const int a = int(std::upper_bound(h.begin(), h.end(), z + 1e-9) - h.begin()) - 1;
    const int b = std::min(a + 1, int(h.size()) - 1);
    const double t =
        b > a ? std::clamp((z - h[std::size_t(a)]) / (h[std::size_t(b)] - h[std::size_t(a)]), 0.0,
                           1.0)
              : 0.0;
    for (int j = 0; j < ct.dims.y(); ++j)
      for (int i = 0; i < ct.dims.x(); ++i) {
        const Eigen::Vector3d w = ct.world(Eigen::Vector3d(i, j, k));
        const double v = (1 - t) * sample(a, w) + (t > 0 ? t * sample(b, w) : 0.0);
        ct.hu[std::size_t(ct.index(i, j, k))] = std::int16_t(std::lround(v));
      }
  });
  return ct;
}

// The stack as a volume: as is when the slices are evenly spaced along the
// normal, else resampled (noted in ct.notes); refused where that would be wrong.
CtVolume stackToVolume(Stack s, const std::string& directory) {
  const int n = int(s.positions.size());
  std::vector<int> order(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) order[std::size_t(i)] = i;
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return s.positions[std::size_t(a)].dot(s.normal) < s.positions[std::size_t(b)].dot(s.normal);
  });
  Stack sorted = s;
  for (int i = 0; i < n; ++i) {
    sorted.positions[std::size_t(i)] = s.positions[std::size_t(order[std::size_t(i)])];
    sorted.pixels[std::size_t(i)] = std::move(s.pixels[std::size_t(order[std::size_t(i)])]);
  }
  std::vector<double> gaps;
  for (int i = 1; i < n; ++i)
    gaps.push_back((sorted.positions[std::size_t(i)] - sorted.positions[std::size_t(i - 1)])
                       .dot(sorted.normal));
  std::vector<double> g = gaps;
  std::nth_element(g.begin(), g.begin() + std::ptrdiff_t(g.size() / 2), g.end());
  const double dz = g[g.size() / 2];
  const double minGap = *std::min_element(gaps.begin(), gaps.end());
  const double maxGap = *std::max_element(gaps.begin(), gaps.end());
  if (!(minGap > 1e-3))
    throw inputError(directory, 0,
                     "two slices at the same position (several series without a Series Instance "
                     "UID?); give a directory with one series");
  if (maxGap > 3 * dz + 1e-3) {
    char b[200];
    std::snprintf(b, sizeof b,
                  "a gap of %.1f mm in the slices (%.2f mm apart elsewhere): slices missing",
                  maxGap, dz);
    throw inputError(directory, 0, b);
  }
  const Eigen::Vector3d step = (sorted.positions.back() - sorted.positions.front()) / (n - 1);
  const double tiltDeg =
      std::atan2((step - step.dot(sorted.normal) * sorted.normal).norm(), step.dot(sorted.normal)) *
      180 / M_PI;
  if (tiltDeg > 30) throw inputError(directory, 0, "gantry tilt above 30 deg: not resampled");
  const bool even = maxGap - minGap <= 1e-3 * std::max(1.0, dz);
  std::vector<std::string> notes;
  if (tiltDeg > 0.01 || !even) {
    CtVolume ct = resampleStack(sorted, dz, directory);
    char b[200];
    if (tiltDeg > 0.01)
      std::snprintf(b, sizeof b, "gantry tilt %.1f deg: resampled to the slice normal", tiltDeg);
    else
      std::snprintf(b, sizeof b, "uneven slice spacing (%.2f-%.2f mm): resampled to %.2f mm",
                    minGap, maxGap, dz);
    ct.notes.push_back(b);
    return ct;
  }
  CtVolume ct;
  ct.source = directory;
  ct.dims = Eigen::Vector3i(sorted.columns, sorted.rows, n);
  ct.spacing = Eigen::Vector3d(
      sorted.pixel.x(), sorted.pixel.y(),
      (sorted.positions.back() - sorted.positions.front()).dot(sorted.normal) / (n - 1));
  ct.origin = sorted.positions.front();
  ct.direction << sorted.row, sorted.col, sorted.normal;
  const std::size_t plane = std::size_t(sorted.columns) * sorted.rows;
  ct.hu.resize(plane * std::size_t(n));
  for (int k = 0; k < n; ++k)
    std::copy(sorted.pixels[std::size_t(k)].begin(), sorted.pixels[std::size_t(k)].end(),
              ct.hu.begin() + std::ptrdiff_t(plane * std::size_t(k)));
  return ct;
}

// The stack's voxels against kMaxCtVoxels and the memory budget, before any
// pixel is read: its slices as read, plus the volume they are copied into.
void checkStackSize(const std::vector<DicomImage>& images, const std::string& directory) {
  double voxels = 0;
  for (const DicomImage& im : images) voxels += double(im.rows) * im.columns * im.frames;
  const DicomImage& first = images.front();
  const std::string value = std::to_string(first.columns) + " x " + std::to_string(first.rows) +
                            " x " + std::to_string(int(voxels / first.rows / first.columns));
  checkLimit(directory, "DICOM stack (" + value + "): voxels", voxels, double(kMaxCtVoxels));
  checkMemory(directory, "DICOM stack", value, voxels * 2 * sizeof(std::int16_t));
}

std::string plural(int n, const char* what) {
  return std::to_string(n) + " " + what + (n == 1 ? "" : "s");
}

// "skipped 3 files (localizer), 1 file (fewer than 8 slices of one geometry)".
std::string skippedText(const std::map<std::string, int>& skipped) {
  if (skipped.empty()) return "";
  std::string text = "skipped";
  for (const auto& [why, n] : skipped) text += " " + plural(n, "file") + " (" + why + "),";
  text.pop_back();
  return text;
}

// The study's records from the stack's first slice (CtMetadata).
// A header string for the sheet: at most 64 bytes (LO), printable ASCII
// (control bytes blanked, other character sets' bytes shown as '?').
std::string record(const char* value) {
  std::string v = trimmed(value).substr(0, 64);
  for (char& c : v) {
    const unsigned char u = static_cast<unsigned char>(c);
    if (u < 0x20 || u == 0x7f) c = ' ';
    if (u >= 0x80) c = '?';
  }
  while (!v.empty() && v.back() == ' ') v.pop_back();
  return v;
}

CtMetadata metadataOf(const Scanner& s, const std::string& file) {
  CtMetadata m;
  m.format = "DICOM";
  const char* f = file.c_str();
  m.patientId = record(s.GetValue(f, kPatientId));
  m.studyId = record(s.GetValue(f, kStudyId));
  m.studyDate = record(s.GetValue(f, kStudyDate));
  if (m.studyDate.size() == 8 && std::all_of(m.studyDate.begin(), m.studyDate.end(),
                                             [](char c) { return c >= '0' && c <= '9'; }))
    m.studyDate =
        m.studyDate.substr(0, 4) + "-" + m.studyDate.substr(4, 2) + "-" + m.studyDate.substr(6);
  const std::vector<double> t = numbers(s.GetValue(f, kSliceThickness));
  if (t.size() == 1 && t[0] > 0 && std::isfinite(t[0])) m.sliceThicknessMm = t[0];
  m.contrast = record(s.GetValue(f, kContrast));
  return m;
}

// The one CT stack under a directory: its images (not yet read), what was skipped, the records.
struct ChosenStack {
  std::vector<DicomImage> images;
  std::map<std::string, int> skipped;
  CtMetadata metadata;
};

ChosenStack chooseStack(const std::string& directory) {
  std::vector<std::string> all;
  throwModuleError(dicomLibrary().listFiles(directory, &all), directory);
  const std::size_t files = all.size();
  if (files > std::size_t(kMaxDicomFiles))
    throw inputError(directory, 0,
                     "number of files " + std::to_string(files) + ": above the limit of " +
                         std::to_string(kMaxDicomFiles));
  // GDCM allocates what an element's length claims: lengths are checked first.
  std::vector<std::string> candidates;
  for (const std::string& f : all)
    if (checkDicomFile(f)) candidates.push_back(f);
  const Scanner scanner(candidates, directory);
  // Files in any name; whatever is not a slice of an image stack is skipped.
  std::map<std::string, std::vector<DicomImage>> stacks;
  std::map<std::string, int> skipped;
  for (const std::string& f : candidates) {
    if (!scanner.IsKey(f.c_str())) {  // not DICOM, or DICOM that GDCM cannot read
      const std::string syntax = dicomTransferSyntax(f);
      if (!syntax.empty()) ++skipped["unreadable by GDCM, transfer syntax " + syntax];
      continue;
    }
    const std::string why = skipReason(scanner, f);
    if (!why.empty()) {
      ++skipped[why];
      continue;
    }
    DicomImage im = describe(scanner, f);
    stacks[im.key].push_back(std::move(im));
  }
  if (stacks.empty() && skipped.empty())
    throw inputError(directory, 0, "no DICOM files in the directory");
  // The CT stacks: the groups of at least kMinSlices planes; smaller ones
  // (a scout taken as axial images, a stray slice) are skipped.
  std::vector<const std::vector<DicomImage>*> volumes;
  for (const auto& [key, images] : stacks) {
    int planes = 0;
    for (const DicomImage& im : images) planes += im.frames;
    if (planes >= kMinSlices)
      volumes.push_back(&images);
    else
      skipped["fewer than 8 slices of one geometry"] += int(images.size());
  }
  if (volumes.empty()) {
    if (stacks.size() == 1 && stacks.begin()->second.size() == 1)
      throw inputError(directory, 0, "not a CT volume: a single 2D DICOM slice");
    throw inputError(directory, 0,
                     "no CT image stack in the directory (" + std::to_string(files) +
                         " files, none " + "a stack of >= 8 axial slices" +
                         (skipped.empty() ? "" : "; " + skippedText(skipped)) + ")");
  }
  if (volumes.size() > 1) {
    std::string list;
    for (const auto* v : volumes) {
      const std::string uid = trimmed(scanner.GetValue(v->front().file.c_str(), kSeriesUid));
      list += (list.empty() ? "" : ", ") + (uid.empty() ? "(no Series UID)" : uid) + " (" +
              std::to_string(v->size()) + " files)";
    }
    throw inputError(directory, 0,
                     "mixed DICOM series, " + std::to_string(volumes.size()) + " series: " + list +
                         "; give a directory with one series");
  }
  ChosenStack chosen{*volumes.front(), std::move(skipped), {}};
  chosen.metadata = metadataOf(scanner, chosen.images.front().file);
  return chosen;
}

}  // namespace

CtMetadata readDicomMetadata(const std::string& directory) {
  return chooseStack(directory).metadata;
}

CtVolume readDicomSeries(const std::string& directory) {
  ChosenStack chosen = chooseStack(directory);
  const std::vector<DicomImage>& images = chosen.images;
  const std::map<std::string, int>& skipped = chosen.skipped;
  checkStackSize(images, directory);
  Stack s;
  s.row = images.front().row, s.col = images.front().col;
  s.normal = s.row.cross(s.col).normalized();
  s.pixel = images.front().pixel;
  s.columns = images.front().columns, s.rows = images.front().rows;
  if (!(s.pixel.minCoeff() > 0))
    throw inputError(images.front().file, 0, "missing voxel spacing (PixelSpacing)");
  for (const DicomImage& im : images) {
    DicomImageData image;
    std::vector<std::int16_t> pixels = readPixels(im.file, im.columns, im.rows, im.frames, image);
    std::vector<Eigen::Vector3d> at{im.position};
    if (im.frames > 1) {
      at.clear();
      for (const auto& p : image.framePositions) at.emplace_back(p[0], p[1], p[2]);
      if (int(at.size()) != im.frames) {  // no per-frame positions: GDCM's origin and spacing
        const Eigen::Vector3d o(image.origin[0], image.origin[1], image.origin[2]);
        at.clear();
        for (int f = 0; f < im.frames; ++f) at.push_back(o + f * image.spacing[2] * s.normal);
      }
    }
    const std::size_t plane = std::size_t(im.columns) * im.rows;
    for (int f = 0; f < im.frames; ++f) {
      s.positions.push_back(at[std::size_t(f)]);
      s.pixels.emplace_back(pixels.begin() + std::ptrdiff_t(plane * f),
                            pixels.begin() + std::ptrdiff_t(plane * (f + 1)));
    }
  }
  CtVolume ct = stackToVolume(std::move(s), directory);
  ct.source = directory;
  ct.metadata = chosen.metadata;
  if (!skipped.empty()) ct.notes.insert(ct.notes.begin(), skippedText(skipped));
  return ct;
}

}  // namespace endoguide
