#pragma once
// DICOM CT series (GDCM) as they come from a PACS: any file names, nested
// directories, DICOMDIR or not, compressed transfer syntaxes (JPEG 2000,
// JPEG lossless, JPEG-LS, RLE, deflate: GDCM's codecs), blank Series
// Instance UIDs, localizers and dose reports among the slices, gantry tilt
// or uneven spacing (resampled to the slice normal), Enhanced CT multi-frame
// objects. DICOM's patient frame is LPS, the world frame as is.
#include <string>

#include "model/ct/ct_volume.h"

namespace endoguide {

// Reads the one CT stack under `directory` (HU = slope * value + intercept).
// A stack = one Series Instance UID, study, frame of reference, orientation,
// pixel spacing and matrix size, of >= 8 planes; anything else is skipped and
// said so in ct.notes, as is any resampling. InputError for no DICOM files,
// several stacks (listed), two slices at one position, missing slices (a gap
// > 3 spacings), a tilt > 30 deg, missing pixel spacing, unreadable or
// corrupt files.
CtVolume readDicomSeries(const std::string& directory);

}  // namespace endoguide
