#pragma once
// Reading and writing CT volumes with their physical geometry (origin,
// spacing, direction) mapped into the world frame, LPS mm (model/ct/ct_volume.h):
// NIfTI (.nii, .nii.gz; its RAS qform/sform is flipped to LPS), NRRD
// (.nrrd, .nhdr; "space" RAS/LAS/LPS honoured), MetaImage (.mha, .mhd; LPS as
// ITK writes it) and DICOM series (a directory, model/ct/ct_dicom.h).
#include <string>

#include "model/ct/ct_volume.h"

namespace endoguide {

// Reads a CT by its extension, or a DICOM series if `path` is a directory,
// and checks it (checkCtVolume). InputError naming the file for anything
// unreadable, corrupt, truncated, 2D, without spacing or without air.
CtVolume readCtVolume(const std::string& path);

// The CT's records (CtMetadata) from its header, without reading the voxels
// (DICOM: of the stack readCtVolume would read). InputError as readCtVolume.
CtMetadata readCtMetadata(const std::string& path);

// True if `path` looks like a CT this reader knows (extension or directory).
bool isCtPath(const std::string& path);

// Writes a NIfTI-1 file (.nii or .nii.gz) with qform and sform and
// ct.metadata.description as descrip, atomically.
void writeNifti(const CtVolume& ct, const std::string& path);

}  // namespace endoguide
