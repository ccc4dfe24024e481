#include "model/ct/ct_io.h"

#include <vtkCallbackCommand.h>
#include <vtkCommand.h>
#include <vtkImageData.h>
#include <vtkMatrix4x4.h>
#include <vtkMetaImageReader.h>
#include <vtkNIFTIImageHeader.h>
#include <vtkNIFTIImageReader.h>
#include <vtkNIFTIImageWriter.h>
#include <vtkNew.h>
#include <vtkNrrdReader.h>
#include <vtkPointData.h>
#include <vtkShortArray.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <type_traits>

#include "model/base/atomic_file.h"
#include "model/base/error.h"
#include "model/ct/ct_dicom.h"
#include "model/ct/ct_header_limits.h"

namespace endoguide {

namespace fs = std::filesystem;

namespace {

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), ::tolower);
  return s;
}

bool endsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// Collects VTK's error messages instead of letting them reach stderr.
struct VtkErrors {
  std::string first;
  vtkNew<vtkCallbackCommand> callback;
  explicit VtkErrors(vtkObject* object) {
    callback->SetClientData(this);
    callback->SetCallback([](vtkObject*, unsigned long, void* self, void* data) {
      auto* errors = static_cast<VtkErrors*>(self);
      if (errors->first.empty() && data) errors->first = static_cast<const char*>(data);
    });
    object->AddObserver(vtkCommand::ErrorEvent, callback);
    object->AddObserver(vtkCommand::WarningEvent, callback);
  }
};

// Silences VTK's global output window (pipeline errors) while reading.
struct QuietVtk {
  int previous = vtkObject::GetGlobalWarningDisplay();
  QuietVtk() { vtkObject::GlobalWarningDisplayOff(); }
  ~QuietVtk() { vtkObject::SetGlobalWarningDisplay(previous); }
};

template <typename T>
void toHu(const T* data, std::int64_t n, double slope, double intercept,
          std::vector<std::int16_t>& hu) {
  hu.resize(std::size_t(n));
  // Integer voxels, slope 1 and a whole intercept (as scanners write them):
  // the same sum in integers, without rounding.
  if constexpr (std::is_integral_v<T> && sizeof(T) <= 4) {
    if (slope == 1 && intercept == std::round(intercept) && std::abs(intercept) < 1e9) {
      const std::int64_t b = std::int64_t(intercept);
      for (std::int64_t i = 0; i < n; ++i)
        hu[std::size_t(i)] = std::int16_t(std::clamp<std::int64_t>(data[i] + b, -32768, 32767));
      return;
    }
  }
  for (std::int64_t i = 0; i < n; ++i) {
    const double v = std::round(slope * double(data[i]) + intercept);
    hu[std::size_t(i)] =
        std::int16_t(std::isfinite(v) ? std::clamp(v, -32768.0, 32767.0) : -32768.0);
  }
}

// The voxels of a reader's output as HU (slope * value + intercept).
void imageToHu(vtkImageData* image, const std::string& path, double slope, double intercept,
               CtVolume& ct) {
  vtkDataArray* scalars = image ? image->GetPointData()->GetScalars() : nullptr;
  if (!scalars || scalars->GetNumberOfComponents() != 1)
    throw inputError(path, 0, "no scalar voxel data (not a CT volume)");
  int d[3];
  image->GetDimensions(d);
  ct.dims = Eigen::Vector3i(d[0], d[1], d[2]);
  const std::int64_t n = ct.voxels();
  if (scalars->GetNumberOfTuples() != n) throw inputError(path, 0, "truncated voxel data");
  void* p = scalars->GetVoidPointer(0);
  switch (scalars->GetDataType()) {
    case VTK_SHORT:
      toHu(static_cast<const std::int16_t*>(p), n, slope, intercept, ct.hu);
      break;
    case VTK_UNSIGNED_SHORT:
      toHu(static_cast<const std::uint16_t*>(p), n, slope, intercept, ct.hu);
      break;
    case VTK_INT:
      toHu(static_cast<const std::int32_t*>(p), n, slope, intercept, ct.hu);
      break;
    case VTK_UNSIGNED_INT:
      toHu(static_cast<const std::uint32_t*>(p), n, slope, intercept, ct.hu);
      break;
    case VTK_CHAR:
    case VTK_SIGNED_CHAR:
      toHu(static_cast<const std::int8_t*>(p), n, slope, intercept, ct.hu);
      break;
    case VTK_UNSIGNED_CHAR:
      toHu(static_cast<const std::uint8_t*>(p), n, slope, intercept, ct.hu);
      break;
    case VTK_FLOAT:
      toHu(static_cast<const float*>(p), n, slope, intercept, ct.hu);
      break;
    case VTK_DOUBLE:
      toHu(static_cast<const double*>(p), n, slope, intercept, ct.hu);
      break;
    default:
      throw inputError(path, 0,
                       "unsupported voxel type " + std::string(scalars->GetDataTypeAsString()));
  }
}

void readWith(vtkImageReader2* reader, const std::string& path, const char* format) {
  QuietVtk quiet;
  VtkErrors errors(reader);
  reader->SetFileName(path.c_str());
  reader->Update();
  if (!errors.first.empty() || reader->GetErrorCode() != 0) {
    std::string msg = errors.first;
    std::replace(msg.begin(), msg.end(), '\n', ' ');
    throw inputError(path, 0,
                     std::string("corrupt or truncated ") + format + " file" +
                         (msg.empty() ? "" : " (" + msg.substr(0, 160) + ")"));
  }
}

// Unit columns of m, their lengths folded into `spacing`.
void splitDirection(const Eigen::Matrix3d& m, CtVolume& ct) {
  for (int a = 0; a < 3; ++a) {
    const double len = m.col(a).norm();
    if (!(len > 0)) throw inputError(ct.source, 0, "degenerate image orientation");
    ct.direction.col(a) = m.col(a) / len;
    ct.spacing[a] *= len;
  }
}

const Eigen::Matrix3d kLpsFromRas = Eigen::Vector3d(-1, -1, 1).asDiagonal();

// NIfTI has no patient, study, date or contrast fields: descrip only.
CtMetadata niftiMetadata(vtkNIFTIImageHeader* h) {
  CtMetadata m;
  m.format = "NIfTI";
  const char* d = h ? h->GetDescrip() : nullptr;
  std::string text = d ? std::string(d).substr(0, 80) : "";
  while (!text.empty() && (text.back() == ' ' || text.back() == '\0')) text.pop_back();
  for (char& c : text) {  // printable ASCII for the sheet
    const unsigned char u = static_cast<unsigned char>(c);
    if (u < 0x20 || u == 0x7f) c = ' ';
    if (u >= 0x80) c = '?';
  }
  m.description = text;
  return m;
}

// Millimetres per unit of NIfTI's space unit (xyzt_units & 7). Converters
// write mm (2); 0 (unknown) is taken as mm. A file in metres or microns was
// read 1000x off in size (held-out campaign, session 8).
double niftiMmPerUnit(int xyztUnits, const std::string& path) {
  switch (xyztUnits & 7) {
    case 0:
    case 2:
      return 1;
    case 1:
      return 1000;
    case 3:
      return 1e-3;
  }
  throw inputError(path, 0,
                   "field 'xyzt_units': space unit " + std::to_string(xyztUnits & 7) +
                       " (NIfTI knows 1 m, 2 mm, 3 um)");
}

CtVolume readNifti(const std::string& path) {
  vtkNew<vtkNIFTIImageReader> reader;
  {
    QuietVtk quiet;
    if (!reader->CanReadFile(path.c_str()))
      throw inputError(path, 0, "not a NIfTI file (bad header)");
  }
  readWith(reader, path, "NIfTI");
  CtVolume ct;
  ct.source = path;
  vtkNIFTIImageHeader* h = reader->GetNIFTIHeader();
  ct.metadata = niftiMetadata(h);
  if (h->GetDim(0) < 3 || h->GetDim(3) <= 1)
    throw inputError(path, 0,
                     "not a CT volume: a 2D image (" +
                         std::to_string(std::max<long>(h->GetDim(3), 1)) + " slice)");
  for (int a = 1; a <= 3; ++a)
    if (!(h->GetPixDim(a) > 0 && std::isfinite(h->GetPixDim(a)))) {
      char text[120];
      std::snprintf(text, sizeof text, "field 'pixdim[%d]': %g (the voxel spacing must be > 0)", a,
                    h->GetPixDim(a));
      throw inputError(path, 0, text);
    }
  // A NaN slope made every voxel NaN -> 0 HU, and the scan "had no trachea".
  if (!std::isfinite(h->GetSclSlope()) || !std::isfinite(h->GetSclInter()))
    throw inputError(path, 0,
                     "scl_slope / scl_inter not finite numbers: the voxels have no HU values");
  const double slope = reader->GetRescaleSlope() != 0 ? reader->GetRescaleSlope() : 1.0;
  imageToHu(reader->GetOutput(), path, slope, reader->GetRescaleIntercept(), ct);
  double s[3], o[3];
  reader->GetOutput()->GetSpacing(s);
  reader->GetOutput()->GetOrigin(o);
  ct.spacing = Eigen::Vector3d(s[0], s[1], s[2]);
  // VTK data coordinates x = o + s .* ijk; RAS = M x (sform preferred, as
  // scanners write it), LPS = diag(-1,-1,1) RAS.
  vtkMatrix4x4* m = h->GetSFormCode() > 0 ? reader->GetSFormMatrix() : reader->GetQFormMatrix();
  Eigen::Matrix3d rot = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  if (m)
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) rot(r, c) = m->GetElement(r, c);
      t[r] = m->GetElement(r, 3);
    }
  ct.origin = kLpsFromRas * (rot * Eigen::Vector3d(o[0], o[1], o[2]) + t);
  splitDirection(kLpsFromRas * rot, ct);
  const double mm = niftiMmPerUnit(h->GetXYZTUnits(), path);
  ct.origin *= mm, ct.spacing *= mm;
  return ct;
}

// Text header of NRRD ("key: value") or MetaImage ("Key = Value"), keys lower case.
std::map<std::string, std::string> readHeader(const std::string& path, bool nrrd) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw inputError(path, 0, "cannot open file");
  std::map<std::string, std::string> keys;
  std::string line;
  int lineNo = 0;
  while (std::getline(in, line) && lineNo < 200) {
    ++lineNo;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (nrrd && lineNo == 1) {
      if (line.rfind("NRRD", 0) != 0) throw inputError(path, 1, "not a NRRD file (no NRRD magic)");
      continue;
    }
    if (nrrd && line.empty()) break;  // data follows
    if (line.empty() || line[0] == '#') continue;
    const std::size_t at = nrrd ? line.find(": ") : line.find('=');
    if (at == std::string::npos) {
      if (nrrd) continue;
      throw inputError(path, lineNo, "not a MetaImage header line");
    }
    std::string key = lower(line.substr(0, at)), value = line.substr(at + (nrrd ? 2 : 1));
    key.erase(key.find_last_not_of(" \t") + 1);
    value.erase(0, value.find_first_not_of(" \t"));
    keys[key] = value;
    if (!nrrd && key == "elementdatafile") break;
  }
  return keys;
}

std::vector<double> numbers(std::string text) {
  for (char& c : text)
    if (c == '(' || c == ')' || c == ',') c = ' ';
  std::istringstream in(text);
  std::vector<double> v;
  std::string word;
  while (in >> word) {
    try {
      v.push_back(std::stod(word));
    } catch (...) {
      v.push_back(std::nan(""));
    }
  }
  return v;
}

CtVolume readNrrd(const std::string& path) {
  const auto keys = readHeader(path, true);
  const auto get = [&](const char* k) {
    auto it = keys.find(k);
    return it == keys.end() ? std::string() : it->second;
  };
  if (get("dimension") != "3")
    throw inputError(path, 0, "not a CT volume: NRRD dimension " + get("dimension") + " (need 3)");
  // The geometry first: VTK reads zero space directions as "no scalar data".
  CtVolume ct;
  ct.source = path;
  const std::string space = lower(get("space"));
  Eigen::Vector3d flip(1, 1, 1);  // world LPS from the file's space
  if (space == "right-anterior-superior" || space == "ras")
    flip = {-1, -1, 1};
  else if (space == "left-anterior-superior" || space == "las")
    flip = {1, -1, 1};
  else if (!space.empty() && space != "left-posterior-superior" && space != "lps")
    throw inputError(path, 0, "field 'space': unsupported NRRD space '" + space + "'");
  const std::vector<double> dirs = numbers(get("space directions"));
  const std::vector<double> spacings = numbers(get("spacings"));
  ct.spacing = Eigen::Vector3d::Ones();
  if (dirs.size() == 9) {
    Eigen::Matrix3d m;
    for (int a = 0; a < 3; ++a)
      m.col(a) = flip.asDiagonal() * Eigen::Vector3d(dirs[3 * a], dirs[3 * a + 1], dirs[3 * a + 2]);
    if (!m.allFinite()) throw inputError(path, 0, "field 'space directions': not numbers");
    splitDirection(m, ct);
  } else if (spacings.size() == 3) {
    ct.spacing = Eigen::Vector3d(spacings[0], spacings[1], spacings[2]);
    if (!(ct.spacing.allFinite() && ct.spacing.minCoeff() > 0))
      throw inputError(path, 0, "field 'spacings': '" + get("spacings") + "' (each must be > 0)");
  } else {
    throw inputError(path, 0, "missing voxel spacing (no 'space directions' or 'spacings')");
  }
  const std::vector<double> o = numbers(get("space origin"));
  if (o.size() == 3) ct.origin = flip.asDiagonal() * Eigen::Vector3d(o[0], o[1], o[2]);
  if (!ct.origin.allFinite())
    throw inputError(path, 0, "field 'space origin': '" + get("space origin") + "': not numbers");
  vtkNew<vtkNrrdReader> reader;
  readWith(reader, path, "NRRD");
  imageToHu(reader->GetOutput(), path, 1.0, 0.0, ct);
  return ct;
}

CtVolume readMetaImage(const std::string& path) {
  const auto keys = readHeader(path, false);
  const auto get = [&](const char* k) {
    auto it = keys.find(k);
    return it == keys.end() ? std::string() : it->second;
  };
  if (get("ndims") != "3")
    throw inputError(path, 0, "not a CT volume: MetaImage NDims " + get("ndims") + " (need 3)");
  const std::vector<double> s = numbers(get("elementspacing"));
  if (s.size() != 3) throw inputError(path, 0, "missing voxel spacing (ElementSpacing)");
  vtkNew<vtkMetaImageReader> reader;
  readWith(reader, path, "MetaImage");
  CtVolume ct;
  ct.source = path;
  imageToHu(reader->GetOutput(), path, 1.0, 0.0, ct);
  ct.spacing = Eigen::Vector3d(s[0], s[1], s[2]);
  std::vector<double> o = numbers(get("offset"));
  if (o.size() != 3) o = numbers(get("origin"));
  if (o.size() != 3) o = numbers(get("position"));
  if (o.size() == 3) ct.origin = Eigen::Vector3d(o[0], o[1], o[2]);
  std::vector<double> m = numbers(get("transformmatrix"));
  if (m.size() != 9) m = numbers(get("rotation"));
  if (m.size() != 9) m = numbers(get("orientation"));
  // ITK's convention: the first three numbers are the direction of the i axis.
  if (m.size() == 9)
    for (int a = 0; a < 3; ++a)
      ct.direction.col(a) = Eigen::Vector3d(m[3 * a], m[3 * a + 1], m[3 * a + 2]);
  return ct;
}

}  // namespace

bool isCtPath(const std::string& path) {
  const std::string p = lower(path);
  if (fs::is_directory(path)) return true;
  for (const char* ext : {".nii", ".nii.gz", ".nrrd", ".nhdr", ".mha", ".mhd"})
    if (endsWith(p, ext)) return true;
  return false;
}

CtVolume readCtVolume(const std::string& path) {
  if (!fs::exists(path)) throw inputError(path, 0, "file not found");
  checkCtHeader(path);  // before VTK trusts the header (ct_header_limits.h)
  const std::string p = lower(path);
  CtVolume ct;
  if (fs::is_directory(path))
    ct = readDicomSeries(path);
  else if (endsWith(p, ".nii") || endsWith(p, ".nii.gz"))
    ct = readNifti(path);
  else if (endsWith(p, ".nrrd") || endsWith(p, ".nhdr"))
    ct = readNrrd(path);
  else if (endsWith(p, ".mha") || endsWith(p, ".mhd"))
    ct = readMetaImage(path);
  else
    throw inputError(
        path, 0,
        "unknown CT format (use a DICOM directory, .nii, .nii.gz, .nrrd, .nhdr, .mha, .mhd)");
  checkCtVolume(ct);
  if (endsWith(p, ".nrrd") || endsWith(p, ".nhdr")) ct.metadata.format = "NRRD";
  if (endsWith(p, ".mha") || endsWith(p, ".mhd")) ct.metadata.format = "MetaImage";
  return ct;
}

CtMetadata readCtMetadata(const std::string& path) {
  if (!fs::exists(path)) throw inputError(path, 0, "file not found");
  checkCtHeader(path);
  const std::string p = lower(path);
  if (fs::is_directory(path)) return readDicomMetadata(path);
  if (endsWith(p, ".nii") || endsWith(p, ".nii.gz")) {
    vtkNew<vtkNIFTIImageReader> reader;
    QuietVtk quiet;
    if (!reader->CanReadFile(path.c_str()))
      throw inputError(path, 0, "not a NIfTI file (bad header)");
    VtkErrors errors(reader);
    reader->SetFileName(path.c_str());
    reader->UpdateInformation();  // the header only
    if (!errors.first.empty()) throw inputError(path, 0, "unreadable NIfTI header");
    return niftiMetadata(reader->GetNIFTIHeader());
  }
  CtMetadata m;
  if (endsWith(p, ".nrrd") || endsWith(p, ".nhdr")) m.format = "NRRD";
  if (endsWith(p, ".mha") || endsWith(p, ".mhd")) m.format = "MetaImage";
  return m;
}

void writeNifti(const CtVolume& ct, const std::string& path) {
  const std::string p = lower(path);
  const std::string ext = endsWith(p, ".nii.gz") ? ".nii.gz" : endsWith(p, ".nii") ? ".nii" : "";
  if (ext.empty()) throw inputError(path, 0, "NIfTI output must end in .nii or .nii.gz");
  vtkNew<vtkImageData> image;
  image->SetDimensions(ct.dims.x(), ct.dims.y(), ct.dims.z());
  image->SetSpacing(ct.spacing.data());
  image->SetOrigin(0, 0, 0);
  vtkNew<vtkShortArray> scalars;
  scalars->SetArray(const_cast<std::int16_t*>(ct.hu.data()), vtkIdType(ct.hu.size()), 1);
  image->GetPointData()->SetScalars(scalars);
  // RAS = diag(-1,-1,1) (origin + direction * (spacing .* ijk)).
  const Eigen::Matrix3d rot = kLpsFromRas * ct.direction;
  const Eigen::Vector3d t = kLpsFromRas * ct.origin;
  vtkNew<vtkMatrix4x4> m;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) m->SetElement(r, c, rot(r, c));
    m->SetElement(r, 3, t[r]);
  }
  writeAtomically(path, [&](const fs::path& tmp) {
    // VTK picks .nii vs .hdr/.img and compression from the whole suffix.
    const fs::path side = tmp.string() + ext;
    vtkNew<vtkNIFTIImageWriter> writer;
    QuietVtk quiet;
    VtkErrors errors(writer);
    writer->SetInputData(image);
    writer->SetFileName(side.c_str());
    if (!ct.metadata.description.empty())
      writer->SetDescription(ct.metadata.description.substr(0, 79).c_str());
    if (rot.determinant() > 0) writer->SetQFormMatrix(m);
    writer->SetSFormMatrix(m);
    writer->Write();
    if (!errors.first.empty() || writer->GetErrorCode() != 0) {
      std::error_code ignored;
      fs::remove(side, ignored);
      throw inputError(path, 0, "cannot write NIfTI file");
    }
    fs::rename(side, tmp);
  });
}

}  // namespace endoguide
