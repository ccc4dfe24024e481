#pragma once
// DICOM CT series (GDCM) as they come from a PACS: any file names, nested
// directories, DICOMDIR or not, compressed transfer syntaxes (JPEG 2000,
// JPEG lossless, JPEG-LS, RLE, deflate: GDCM's codecs), blank Series
// Instance UIDs, localizers and dose reports among the slices, gantry tilt
// or uneven spacing (resampled to the slice normal), Enhanced CT multi-frame
// objects. DICOM's patient frame is LPS, the world frame as is.
#include <cstdint>
#include <string>

#include "model/ct/ct_volume.h"

namespace endoguide {

// Header bounds, checked before anything is allocated (issue 12): exit 2
// naming the file, the field and its value. Generous for real CTs (512 x 512,
// Enhanced CT of a few thousand frames, exports of whole studies).
inline constexpr int kMaxDicomMatrix = 8192;             // Rows, Columns
inline constexpr int kMaxDicomFrames = 20000;            // NumberOfFrames of one object
inline constexpr std::int64_t kMaxDicomFiles = 200'000;  // files under the directory
// BitsAllocated must be 8, 16 or 32; the chosen stack's voxels are held to
// kMaxCtVoxels (model/ct/ct_header_limits.h) and the memory budget.

// Reads the one CT stack under `directory` (HU = slope * value + intercept).
// A stack = one Series Instance UID, study, frame of reference, orientation,
// pixel spacing and matrix size, of >= 8 planes; anything else is skipped and
// said so in ct.notes, as is any resampling. InputError for no DICOM files,
// several stacks (listed), two slices at one position, missing slices (a gap
// > 3 spacings), a tilt > 30 deg, missing pixel spacing, unreadable or
// corrupt files, headers beyond the bounds above.
CtVolume readDicomSeries(const std::string& directory);

// The records of the stack readDicomSeries would read (CtMetadata), without
// reading its pixels; the same InputErrors for a directory without one stack.
CtMetadata readDicomMetadata(const std::string& directory);

}  // namespace endoguide
