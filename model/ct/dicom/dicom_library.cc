// libendoguide_dicom.so: the only code that touches GDCM
// (model/ct/dicom/dicom_library.h).
#include "model/ct/dicom/dicom_library.h"

#include <gdcmAttribute.h>
#include <gdcmDICOMDIRGenerator.h>
#include <gdcmDirectory.h>
#include <gdcmImageChangeTransferSyntax.h>
#include <gdcmImageReader.h>
#include <gdcmImageWriter.h>
#include <gdcmReader.h>
#include <gdcmScanner.h>
#include <gdcmSequenceOfItems.h>
#include <gdcmTrace.h>
#include <gdcmUIDGenerator.h>
#include <gdcmWriter.h>

#include <exception>
#include <filesystem>

namespace endoguide {

namespace {

// GDCM reports problems on std::cerr unless told not to.
struct QuietGdcm {
  QuietGdcm() {
    gdcm::Trace::WarningOff();
    gdcm::Trace::ErrorOff();
    gdcm::Trace::DebugOff();
  }
};

ModuleError inputFailure(const std::string& where, const std::string& message) {
  return {ModuleError::kInput, message, where};
}

ModuleError internal(const std::exception& e) {
  return {ModuleError::kRuntime, std::string("GDCM: ") + e.what(), ""};
}

gdcm::Tag tagOf(std::uint32_t tag) {
  return gdcm::Tag(std::uint16_t(tag >> 16), std::uint16_t(tag));
}

void put(gdcm::DataSet& ds, std::uint16_t group, std::uint16_t element, std::string value,
         gdcm::VR vr) {
  if (value.size() % 2) value.push_back(vr == gdcm::VR::UI ? '\0' : ' ');
  gdcm::DataElement de(gdcm::Tag(group, element));
  de.SetVR(vr);
  de.SetByteValue(value.data(), std::uint32_t(value.size()));
  ds.Replace(de);
}

void putAll(gdcm::DataSet& ds, const std::vector<DicomField>& fields) {
  for (const DicomField& f : fields)
    put(ds, f.group, f.element, f.value, gdcm::VR::GetVRType(f.vr.c_str()));
}

// DicomCodec (model/ct/ct_dicom_write.h): Raw, Jpeg2000, JpegLossless, JpegLs, Rle, Deflate.
gdcm::TransferSyntax::TSType syntaxOf(int codec) {
  switch (codec) {
    case 1:
      return gdcm::TransferSyntax::JPEG2000Lossless;
    case 2:
      return gdcm::TransferSyntax::JPEGLosslessProcess14_1;
    case 3:
      return gdcm::TransferSyntax::JPEGLSLossless;
    case 4:
      return gdcm::TransferSyntax::RLELossless;
    case 5:
      return gdcm::TransferSyntax::DeflatedExplicitVRLittleEndian;
  }
  return gdcm::TransferSyntax::ExplicitVRLittleEndian;
}
constexpr int kRaw = 0, kDeflate = 5;

// An int16 image of the planes.
void fillImage(gdcm::Image& image, const DicomImageOut& in) {
  image.SetNumberOfDimensions(in.planes > 1 ? 3 : 2);
  image.SetDimension(0, unsigned(in.columns));
  image.SetDimension(1, unsigned(in.rows));
  if (in.planes > 1) image.SetDimension(2, unsigned(in.planes));
  for (unsigned a = 0; a < 3; ++a) image.SetSpacing(a, in.spacing[a]);
  // One by one: SetOrigin(double[3]) keeps only NumberOfDimensions values.
  for (unsigned a = 0; a < 3; ++a) image.SetOrigin(a, in.origin[a]);
  image.SetDirectionCosines(in.cosines.data());
  image.SetPixelFormat(gdcm::PixelFormat::INT16);
  image.SetPhotometricInterpretation(gdcm::PhotometricInterpretation::MONOCHROME2);
  image.SetTransferSyntax(gdcm::TransferSyntax::ExplicitVRLittleEndian);
  image.SetSlope(1);
  image.SetIntercept(0);
  const std::size_t n = std::size_t(in.columns) * std::size_t(in.rows) * std::size_t(in.planes);
  gdcm::DataElement pixels(gdcm::Tag(0x7fe0, 0x0010));
  pixels.SetByteValue(reinterpret_cast<const char*>(in.hu), std::uint32_t(2 * n));
  image.SetDataElement(pixels);
}

DicomImageData::Scalar scalarOf(gdcm::PixelFormat::ScalarType t) {
  switch (t) {
    case gdcm::PixelFormat::INT8:
      return DicomImageData::kInt8;
    case gdcm::PixelFormat::UINT8:
      return DicomImageData::kUint8;
    case gdcm::PixelFormat::INT16:
      return DicomImageData::kInt16;
    case gdcm::PixelFormat::UINT16:
      return DicomImageData::kUint16;
    case gdcm::PixelFormat::INT32:
      return DicomImageData::kInt32;
    case gdcm::PixelFormat::UINT32:
      return DicomImageData::kUint32;
    default:
      return DicomImageData::kOther;
  }
}

// Frame positions of an Enhanced (multi-frame) image: Per-frame Functional
// Groups > Plane Position > ImagePositionPatient; empty if absent.
std::vector<std::array<double, 3>> framePositions(const gdcm::DataSet& ds) {
  std::vector<std::array<double, 3>> out;
  const gdcm::Tag perFrame(0x5200, 0x9230), planePosition(0x0020, 0x9113);
  if (!ds.FindDataElement(perFrame)) return out;
  gdcm::SmartPointer<gdcm::SequenceOfItems> frames = ds.GetDataElement(perFrame).GetValueAsSQ();
  if (!frames) return out;
  for (gdcm::SequenceOfItems::SizeType i = 1; i <= frames->GetNumberOfItems(); ++i) {
    const gdcm::DataSet& item = frames->GetItem(i).GetNestedDataSet();
    if (!item.FindDataElement(planePosition)) return {};
    gdcm::SmartPointer<gdcm::SequenceOfItems> plane =
        item.GetDataElement(planePosition).GetValueAsSQ();
    if (!plane || plane->GetNumberOfItems() < 1) return {};
    gdcm::Attribute<0x0020, 0x0032> ipp;
    ipp.SetFromDataSet(plane->GetItem(1).GetNestedDataSet());
    out.push_back({ipp[0], ipp[1], ipp[2]});
  }
  return out;
}

class GdcmLibrary final : public DicomLibrary {
 public:
  ModuleError listFiles(const std::string& directory, std::vector<std::string>* files) override
      try {
    QuietGdcm quiet;
    gdcm::Directory dir;
    dir.Load(directory, true);  // nested directories too
    *files = dir.GetFilenames();
    return {};
  } catch (const std::exception& e) {
    return internal(e);
  }

  ModuleError scan(const std::vector<std::string>& files, const std::vector<std::uint32_t>& tags,
                   DicomScan* out) override try {
    QuietGdcm quiet;
    gdcm::Scanner scanner;
    for (std::uint32_t t : tags) scanner.AddTag(tagOf(t));
    if (!scanner.Scan(files)) return inputFailure("", "cannot scan the DICOM directory");
    out->readable.assign(files.size(), false);
    out->values.assign(files.size(), {});
    for (std::size_t i = 0; i < files.size(); ++i) {
      const char* f = files[i].c_str();
      if (!scanner.IsKey(f)) continue;
      out->readable[i] = true;
      for (std::uint32_t t : tags) {
        const char* v = scanner.GetValue(f, tagOf(t));
        out->values[i].push_back(v ? std::optional<std::string>(v) : std::nullopt);
      }
    }
    return {};
  } catch (const std::exception& e) {
    return internal(e);
  }

  DicomImageData readImage(const std::string& file, bool pixels, unsigned columns, unsigned rows,
                           unsigned frames) override try {
    QuietGdcm quiet;
    DicomImageData out;
    gdcm::ImageReader reader;
    reader.SetFileName(file.c_str());
    if (!reader.Read()) return out;
    out.read = true;
    const gdcm::Image& image = reader.GetImage();
    const unsigned* d = image.GetDimensions();
    out.dimensions = image.GetNumberOfDimensions();
    out.dims = {d[0], d[1], out.dimensions == 3 ? d[2] : 1};
    std::copy(image.GetDirectionCosines(), image.GetDirectionCosines() + 6, out.cosines.begin());
    for (int a = 0; a < 3; ++a) out.spacing[a] = image.GetSpacing()[a];
    for (int a = 0; a < 3; ++a) out.origin[a] = image.GetOrigin()[a];
    out.samplesPerPixel = image.GetPixelFormat().GetSamplesPerPixel();
    out.scalar = scalarOf(image.GetPixelFormat().GetScalarType());
    out.pixelSize = int(image.GetPixelFormat().GetPixelSize());
    out.slope = image.GetSlope();
    out.intercept = image.GetIntercept();
    if (!pixels || out.samplesPerPixel != 1 ||
        out.dims != std::array<unsigned, 3>{columns, rows, frames})
      return out;  // the caller refuses it before anything is allocated
    out.buffer.resize(image.GetBufferLength());
    out.bufferRead = image.GetBuffer(out.buffer.data());
    out.deflated = reader.GetFile().GetHeader().GetDataSetTransferSyntax() ==
                   gdcm::TransferSyntax::DeflatedExplicitVRLittleEndian;
    if (const gdcm::ByteValue* raw = image.GetDataElement().GetByteValue())
      out.rawLength = raw->GetLength();
    if (frames > 1) out.framePositions = framePositions(reader.GetFile().GetDataSet());
    return out;
  } catch (const std::exception& e) {
    DicomImageData out;
    out.error = internal(e);
    return out;
  }

  std::string newUid() override {
    gdcm::UIDGenerator uid;
    return uid.Generate();
  }

  ModuleError writeImage(const DicomImageOut& in, const std::vector<DicomField>& fields, int codec,
                         const std::string& file) override try {
    QuietGdcm quiet;
    gdcm::ImageWriter writer;
    fillImage(writer.GetImage(), in);
    putAll(writer.GetFile().GetDataSet(), fields);
    if (codec != kRaw && codec != kDeflate) {
      gdcm::ImageChangeTransferSyntax change;
      change.SetTransferSyntax(syntaxOf(codec));
      change.SetInput(writer.GetImage());
      if (!change.Change()) return inputFailure(file, "cannot compress the DICOM image");
      writer.SetImage(change.GetOutput());
    } else if (codec == kDeflate) {
      writer.GetImage().SetTransferSyntax(syntaxOf(codec));
    }
    writer.SetFileName(file.c_str());
    if (!writer.Write()) return inputFailure(file, "cannot write DICOM file");
    return {};
  } catch (const std::exception& e) {
    return internal(e);
  }

  ModuleError writeObject(const std::vector<DicomField>& fields, const std::string& file) override
      try {
    QuietGdcm quiet;
    gdcm::Writer writer;
    putAll(writer.GetFile().GetDataSet(), fields);
    writer.GetFile().GetHeader().SetDataSetTransferSyntax(
        gdcm::TransferSyntax::ExplicitVRLittleEndian);
    writer.SetFileName(file.c_str());
    if (!writer.Write()) return inputFailure(file, "cannot write DICOM file");
    return {};
  } catch (const std::exception& e) {
    return internal(e);
  }

  ModuleError readText(const std::string& file, std::uint16_t group, std::uint16_t element,
                       std::string* value) override try {
    QuietGdcm quiet;
    gdcm::Reader reader;
    reader.SetFileName(file.c_str());
    if (!reader.Read()) return inputFailure(file, "cannot read DICOM file");
    const gdcm::DataSet& ds = reader.GetFile().GetDataSet();
    const gdcm::Tag t(group, element);
    value->clear();
    if (!ds.FindDataElement(t) || !ds.GetDataElement(t).GetByteValue()) return {};
    const gdcm::ByteValue* v = ds.GetDataElement(t).GetByteValue();
    value->assign(v->GetPointer(), v->GetLength());
    while (!value->empty() && (value->back() == '\0' || value->back() == ' ')) value->pop_back();
    return {};
  } catch (const std::exception& e) {
    return internal(e);
  }

  ModuleError rewriteField(const std::string& file, std::uint16_t group, std::uint16_t element,
                           std::optional<int> number, const std::string& text) override try {
    QuietGdcm quiet;
    gdcm::Reader reader;
    reader.SetFileName(file.c_str());
    if (!reader.Read()) return inputFailure(file, "cannot read DICOM file");
    gdcm::DataSet& ds = reader.GetFile().GetDataSet();
    const gdcm::Tag tag(group, element);
    if (!ds.FindDataElement(tag)) return inputFailure(file, "no such DICOM field");
    gdcm::DataElement de = ds.GetDataElement(tag);
    if (number && de.GetVR() == gdcm::VR::US) {
      const std::uint16_t v = std::uint16_t(*number);
      de.SetByteValue(reinterpret_cast<const char*>(&v), 2);
      ds.Replace(de);
    } else {
      put(ds, group, element, number ? std::to_string(*number) : text, de.GetVR());
    }
    gdcm::Writer writer;
    writer.SetFile(reader.GetFile());
    writer.SetFileName(file.c_str());
    if (!writer.Write()) return inputFailure(file, "cannot write DICOM file");
    return {};
  } catch (const std::exception& e) {
    return internal(e);
  }

  ModuleError writeDicomDirOf(const std::string& root) override try {
    QuietGdcm quiet;
    gdcm::Directory files;
    files.Load(root, true);
    gdcm::DICOMDIRGenerator generator;
    generator.SetFilenames(files.GetFilenames());
    generator.SetRootDirectory(root);
    generator.SetDescriptor("ENDOGUIDE");
    if (!generator.Generate()) return inputFailure(root, "cannot make a DICOMDIR of these files");
    gdcm::Writer writer;
    writer.SetFile(generator.GetFile());
    const std::string file = (std::filesystem::path(root) / "DICOMDIR").string();
    writer.SetFileName(file.c_str());
    if (!writer.Write()) return inputFailure(file, "cannot write DICOM file");
    return {};
  } catch (const std::exception& e) {
    return internal(e);
  }
};

}  // namespace

extern "C" __attribute__((visibility("default"))) DicomLibrary* endoguide_dicom_library() {
  static GdcmLibrary library;
  return &library;
}

}  // namespace endoguide
