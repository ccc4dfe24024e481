#pragma once
// A DICOM file's element lengths, checked before GDCM parses it. GDCM
// allocates the length an element declares before it reads the value, so a
// 600-byte file that claims a 1 GB element ends in std::bad_alloc or the
// OOM killer; deep sequence nesting recurses in its parser. Walked here with
// seeks (values are skipped, not read): every defined length must fit in the
// bytes left in the file and in its enclosing item or sequence, sequences
// nest at most kMaxDicomNesting deep, and a deflated data set must inflate
// to no more than the memory budget (it is then walked inflated).
#include <string>

namespace endoguide {

constexpr int kMaxDicomNesting = 32;  // sequence / item depth (real CTs: 4 or less)

// true: `path` may be handed to GDCM. false: it is not DICOM (no "DICM"
// preamble, and read as a bare data set it makes no sense): skip it, as
// clinical exports hold README files and viewers. InputError naming the
// file, the element (gggg,eeee), its length and what was left, for a file
// with the DICOM preamble that lies.
bool checkDicomFile(const std::string& path);

// The transfer syntax UID (0002,0010) of a Part 10 file; "" for a file without
// the DICM preamble or whose meta group cannot be read. For saying why GDCM
// would not read a file that checkDicomFile let through.
std::string dicomTransferSyntax(const std::string& path);

}  // namespace endoguide
