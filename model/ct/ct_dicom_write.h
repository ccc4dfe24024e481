#pragma once
// Writing DICOM the way scanners and PACS do (GDCM): the test data of the
// DICOM reader (compressed, UID blanked, named by UID, multi-frame, with a
// localizer, a dose report and a DICOMDIR beside the slices).
#include <cstdint>
#include <string>

#include "model/ct/ct_volume.h"

namespace endoguide {

enum class DicomCodec { Raw, Jpeg2000, JpegLossless, JpegLs, Rle, Deflate };

struct DicomWriteOptions {
  DicomCodec codec = DicomCodec::Raw;  // transfer syntax (Raw: explicit VR little endian)
  bool blankSeriesUid = false;         // Series Instance UID present but empty (anonymizers)
  bool namesByUid = false;             // files named by their SOP Instance UID, no extension
  bool namesFileId = false;            // IM000001, ...: DICOM file IDs, as a DICOMDIR names them
  bool multiFrame = false;             // one Enhanced CT Image object holding every slice
};

// Writes one CT Image Storage file per slice (slice_0000.dcm, ...; int16 HU)
// at ct.world(0, 0, k) with ct.direction's first two columns as orientation
// (a third column off the normal is a gantry tilt) into `directory`, which
// must not exist or be empty, with ct.metadata's records (PatientID
// "endoguide" and SliceThickness = the spacing when not given); atomically (a temporary directory
// renamed once complete).
void writeDicomSeries(const CtVolume& ct, const std::string& directory,
                      const DicomWriteOptions& options = {});

// A coronal localizer (scout) of the volume: its mean along y, ImageType
// ORIGINAL\PRIMARY\LOCALIZER, in the series of `sliceFile`.
void writeDicomLocalizer(const CtVolume& ct, const std::string& sliceFile, const std::string& file);

// A radiation dose structured report (no pixels) and a DICOMDIR-like media
// directory object: files a PACS export puts beside the slices.
void writeDicomDoseReport(const std::string& file);
void writeDicomDir(const std::string& file);

// A real DICOMDIR (gdcm::DICOMDIRGenerator): patient, study, series and
// image records of every DICOM file under `root`, written as root/DICOMDIR.
// The files need DICOM file IDs as names (DicomWriteOptions::namesFileId)
// and no compression (GDCM writes the General Purpose CD-R profile: explicit
// VR little endian only).
void writeDicomDirOf(const std::string& root);

// A header that lies: the file rewritten with one numeric field set to
// `value` (US fields such as Rows (0028,0010) as 16 bits, IS fields such as
// NumberOfFrames (0028,0008) as text); the pixels are left as they were.
void setDicomHeaderField(const std::string& file, std::uint16_t group, std::uint16_t element,
                         int value);

// The same with a text value (DS, IS, UI, ... fields such as RescaleSlope
// (0028,1053) or ImagePositionPatient (0020,0032): "nan\\nan\\nan").
void setDicomHeaderText(const std::string& file, std::uint16_t group, std::uint16_t element,
                        const std::string& value);

}  // namespace endoguide
