#pragma once
// DICOM CT series (GDCM): a directory of single-frame slices of one series,
// sorted by ImagePositionPatient along the slice normal. DICOM's patient
// frame is LPS, the world frame as is.
#include <string>

#include "model/ct/ct_volume.h"

namespace endoguide {

// Reads the one series in `directory` (HU = slope * value + intercept).
// InputError for no DICOM files, several series (listed), missing pixel
// spacing or position, uneven slices, unreadable or corrupt files.
CtVolume readDicomSeries(const std::string& directory);

// Writes one CT Image Storage file per slice (slice_0000.dcm, ...; explicit
// VR little endian, int16 HU) into `directory`, which must not exist or be
// empty; atomically (a temporary directory renamed once complete).
void writeDicomSeries(const CtVolume& ct, const std::string& directory);

}  // namespace endoguide
