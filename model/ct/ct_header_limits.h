#pragma once
// What a CT file's header claims, checked before VTK's NIfTI, NRRD and
// MetaImage readers see the file: they trust their headers (a NRRD without
// `sizes` crashes vtkNrrdReader; 30000^3 voxels end in std::bad_alloc). Read
// here: dimensions (3 or more, each >= 1), the voxel type, the bytes the
// voxels need against the memory budget (model/base/resource_limits.h) and
// kMaxCtVoxels, the bytes the file (or its data file) really holds when the
// data are uncompressed, and detached data files, which must be one plain
// file beside the header (no path, no list, no pattern).
#include <cstdint>
#include <string>

namespace endoguide {

constexpr std::int64_t kMaxCtVoxels = std::int64_t(2) << 30;  // 2^31: a 2048^3 scan at most fits
constexpr int kMaxHeaderLines = 1000;                         // NRRD / MetaImage header lines

// InputError naming the file and the field for a header that lies or asks
// too much. Files of other formats (and DICOM directories) pass unchecked.
void checkCtHeader(const std::string& path);

}  // namespace endoguide
