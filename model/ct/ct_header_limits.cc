#include "model/ct/ct_header_limits.h"

#include <zlib.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <vector>

#include "model/base/error.h"
#include "model/base/input_file.h"
#include "model/base/resource_limits.h"

namespace endoguide {

namespace fs = std::filesystem;

namespace {

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return char(std::tolower(c)); });
  return s;
}

bool endsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

std::string trim(std::string s) {
  s.erase(0, s.find_first_not_of(" \t\r"));
  s.erase(s.find_last_not_of(" \t\r") + 1);
  return s;
}

// Voxels and bytes of `dims`, refused above kMaxCtVoxels or the memory budget.
void checkSize(const std::string& path, const std::string& key,
               const std::vector<std::int64_t>& dims, double bytesPerVoxel) {
  std::string value;
  double voxels = 1;
  for (std::int64_t d : dims) {
    value += (value.empty() ? "" : " ") + std::to_string(d);
    voxels *= double(d);
  }
  checkLimit(path, key + " (" + value + "): voxels", voxels, double(kMaxCtVoxels));
  // The voxels as read, plus the HU copy the volume keeps.
  checkMemory(path, key, value, voxels * (bytesPerVoxel + 2));
}

void checkDims(const std::string& path, const std::string& key,
               const std::vector<std::int64_t>& dims) {
  if (dims.size() < 3)
    throw inputError(
        path, 0,
        "not a CT volume: a " + std::to_string(dims.size()) + "D image (field '" + key + "')");
  for (std::int64_t d : dims)
    if (d < 1)
      throw inputError(path, 0,
                       "field '" + key + "': dimension " + std::to_string(d) + " (must be >= 1)");
}

// ---- NIfTI-1 (348-byte header) and NIfTI-2 (540), either byte order, maybe gzipped.

template <class T>
T field(const unsigned char* h, std::size_t offset, bool swap) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, h + offset, sizeof(T));
  if (swap) std::reverse(b, b + sizeof(T));
  T v;
  std::memcpy(&v, b, sizeof(T));
  return v;
}

// The bytes a gzip file inflates to, read through to its end; InputError for a
// stream that is corrupt or cut short. VTK's NIfTI reader filled the missing
// voxels of a truncated .nii.gz with zeros without a word (held-out campaign,
// session 8). Costs one inflate of the file (~0.3 s for a 150 MB CT).
std::int64_t inflatedSize(const std::string& path) {
  gzFile f = gzopen(path.c_str(), "rb");
  if (!f) throw inputError(path, 0, "cannot open file");
  std::vector<char> buffer(1 << 20);
  std::int64_t total = 0;
  for (int got; (got = gzread(f, buffer.data(), unsigned(buffer.size()))) > 0;) total += got;
  int status = Z_OK;
  std::string why = gzerror(f, &status);  // "<path>: unexpected end of file"
  if (why.rfind(path + ": ", 0) == 0) why.erase(0, path.size() + 2);
  gzclose(f);
  if (status != Z_OK && status != Z_STREAM_END)
    throw inputError(path, 0, "corrupt or truncated gzip stream (" + why + ")");
  return total;
}

void checkNifti(const std::string& path, bool gz) {
  std::array<unsigned char, 540> h{};
  int got = 0;
  if (gz) {
    gzFile f = gzopen(path.c_str(), "rb");
    if (!f) throw inputError(path, 0, "cannot open file");
    got = gzread(f, h.data(), unsigned(h.size()));
    gzclose(f);
    if (got < 0) throw inputError(path, 0, "corrupt gzip stream");
  } else {
    std::ifstream in(path, std::ios::binary);
    in.read(reinterpret_cast<char*>(h.data()), std::streamsize(h.size()));
    got = int(in.gcount());
  }
  if (got < 348) throw inputError(path, 0, "not a NIfTI file (header shorter than 348 bytes)");
  const std::int32_t raw = field<std::int32_t>(h.data(), 0, false);
  const bool swap = raw != 348 && raw != 540;
  const std::int32_t sizeofHdr = swap ? field<std::int32_t>(h.data(), 0, true) : raw;
  if (sizeofHdr != 348 && sizeofHdr != 540)
    throw inputError(path, 0, "not a NIfTI file (sizeof_hdr " + std::to_string(raw) + ")");
  if (sizeofHdr == 540 && got < 540) throw inputError(path, 0, "truncated NIfTI-2 header");
  const bool two = sizeofHdr == 540;
  std::vector<std::int64_t> dims;
  const std::int64_t rank =
      two ? field<std::int64_t>(h.data(), 16, swap) : field<std::int16_t>(h.data(), 40, swap);
  if (rank < 1 || rank > 7)
    throw inputError(path, 0, "field 'dim[0]': " + std::to_string(rank) + " (must be 1..7)");
  for (int a = 1; a <= rank; ++a)
    dims.push_back(two ? field<std::int64_t>(h.data(), 16 + 8 * a, swap)
                       : field<std::int16_t>(h.data(), 40 + 2 * a, swap));
  checkDims(path, "dim", dims);
  // VTK allocates by the magic and datatype, not by bitpix: a file with
  // neither (fuzz_ct_header: datatype 192, no "n+1") made it allocate 9 GB.
  const char* magic = reinterpret_cast<const char*>(h.data()) + (two ? 4 : 344);
  if (two ? std::memcmp(magic, "n+2\0\r\n\032\n", 8) != 0
          : std::memcmp(magic, "n+1\0", 4) != 0 && std::memcmp(magic, "ni1\0", 4) != 0)
    throw inputError(path, 0, "not a NIfTI file (field 'magic' is not n+1, ni1 or n+2)");
  const int datatype =
      two ? field<std::int16_t>(h.data(), 12, swap) : field<std::int16_t>(h.data(), 70, swap);
  static const std::map<int, int> kBitsOfDatatype = {
      {2, 8},      {4, 16},     {8, 32},     {16, 32},  {32, 64},   {64, 64},
      {128, 24},   {256, 8},    {512, 16},   {768, 32}, {1024, 64}, {1280, 64},
      {1536, 128}, {1792, 128}, {2048, 256}, {2304, 32}};
  const auto known = kBitsOfDatatype.find(datatype);
  if (known == kBitsOfDatatype.end())
    throw inputError(path, 0, "field 'datatype': " + std::to_string(datatype) + " (no NIfTI type)");
  const int bitpix =
      two ? field<std::int16_t>(h.data(), 14, swap) : field<std::int16_t>(h.data(), 72, swap);
  if (bitpix != known->second)
    throw inputError(path, 0,
                     "field 'bitpix': " + std::to_string(bitpix) + " (datatype " +
                         std::to_string(datatype) + " has " + std::to_string(known->second) + ")");
  checkSize(path, "dim", dims, bitpix / 8.0);
  const double offset = two ? double(field<std::int64_t>(h.data(), 168, swap))
                            : double(field<float>(h.data(), 108, swap));
  if (!(offset >= 0 && offset < 1e12))
    throw inputError(path, 0,
                     "field 'vox_offset': " + std::to_string(offset) + " (not a file offset)");
  double voxels = 1;
  for (std::int64_t d : dims) voxels *= double(d);
  const double need = std::max(offset, double(sizeofHdr)) + voxels * bitpix / 8;
  const double have = gz ? double(inflatedSize(path)) : double(fs::file_size(path));
  if (have < need && !endsWith(lower(path), ".hdr"))
    throw inputError(path, 0,
                     std::string("truncated NIfTI: the header needs ") +
                         std::to_string(std::int64_t(need)) + " bytes, the file has " +
                         std::to_string(std::int64_t(have)) + (gz ? " inflated" : ""));
}

// ---- NRRD and MetaImage text headers.

struct TextHeader {
  std::map<std::string, std::string> keys;  // lower-case keys
  std::uintmax_t bytes = 0;                 // header length in the file (attached data follow)
};

TextHeader readTextHeader(const std::string& path, bool nrrd) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw inputError(path, 0, "cannot open file");
  TextHeader header;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    if (number > kMaxHeaderLines)
      throw inputError(path, number,
                       "header longer than " + std::to_string(kMaxHeaderLines) + " lines");
    if (line.size() > 65536) throw inputError(path, number, "header line longer than 64 KiB");
    header.bytes = std::uintmax_t(in.tellg());
    const std::string t = trim(line);
    // Text only, a valid magic: VTK's NRRD reader hung (> 30 s, fuzz) on a magic
    // line "NRRD0" followed by binary bytes.
    if (line.find('\0') != std::string::npos)
      throw inputError(path, number, "header: a NUL byte (not a text header)");
    if (nrrd && number == 1) {
      if (t.size() != 8 || t.rfind("NRRD000", 0) != 0 || t[7] < '1' || t[7] > '5')
        throw inputError(path, 1, "not a NRRD file (magic NRRD0001 .. NRRD0005 expected)");
      continue;
    }
    if (nrrd && t.empty()) return header;  // attached data follow
    if (t.empty() || t[0] == '#') continue;
    // A NRRD field is "name: description" (colon, space) for VTK as in the
    // format's definition; "name:value" is no field to it (fuzz: "sizes:4 4 4"
    // made its reader SEGV, "data file:x" made it read the header as voxels).
    const std::size_t at = nrrd ? t.find(": ") : t.find('=');
    if (nrrd && at == std::string::npos && t.find(":=") == std::string::npos &&
        t.find(':') != std::string::npos)
      throw inputError(path, number, "header: '" + t.substr(0, 60) + "': write 'field: value'");
    if (at == std::string::npos) continue;
    // NRRD field names are case-sensitive for VTK: "dimenSion" is no dimension to it
    // (fuzz: a SEGV in VTK's NRRD reader), so no lower-casing here.
    std::string key = nrrd ? trim(t.substr(0, at)) : lower(trim(t.substr(0, at)));
    std::string value = trim(t.substr(at + 1));
    if (nrrd && !value.empty() && value[0] == '=') value = trim(value.substr(1));  // "key:=value"
    // Once each (fuzz: a header giving dimension, sizes, endian, encoding and data
    // file twice made VTK's NRRD reader SEGV).
    if (!header.keys.emplace(key, value).second)
      throw inputError(path, number, "header: field '" + key + "' given twice");
    if (!nrrd && key == "elementdatafile") return header;
  }
  if (!in.eof()) throw inputError(path, 0, "unreadable header");
  header.bytes = fs::file_size(path);
  // VTK's NRRD reader looks for each line's end and never stops without one
  // (fuzz: a detached header ending in "binar" hung it).
  if (nrrd && header.bytes > 0) {
    std::ifstream last(path, std::ios::binary);
    last.seekg(-1, std::ios::end);
    if (last.get() != '\n') throw inputError(path, 0, "header: the last line has no line end");
  }
  return header;
}

std::vector<std::int64_t> integers(const std::string& path, const std::string& key,
                                   const std::string& text) {
  std::istringstream in(text);
  std::vector<std::int64_t> v;
  std::string word;
  while (in >> word) {
    std::size_t used = 0;
    long long x = 0;
    try {
      x = std::stoll(word, &used);
    } catch (...) {
      used = 0;
    }
    if (used != word.size())
      throw inputError(path, 0, "field '" + key + "': '" + word + "' is not an integer");
    v.push_back(x);
  }
  return v;
}

// A detached data file: one plain file beside the header.
fs::path dataFile(const std::string& path, const std::string& key, const std::string& name) {
  if (name.empty()) throw inputError(path, 0, "field '" + key + "': empty");
  const std::string l = lower(name);
  if (l.rfind("list", 0) == 0 || name.find('%') != std::string::npos ||
      name.find(' ') != std::string::npos)
    throw inputError(path, 0,
                     "field '" + key + "': '" + name + "': only one data file is supported");
  const fs::path rel(name);
  if (rel.is_absolute() || rel.has_parent_path() || name == "." || name == "..")
    throw inputError(path, 0,
                     "field '" + key + "': '" + name +
                         "': the data file must lie beside the header (a plain file name)");
  const fs::path file = fs::path(path).parent_path() / rel;
  std::error_code ec;
  if (!fs::is_regular_file(file, ec))
    throw inputError(path, 0,
                     "field '" + key + "': data file '" + name + "' not found (or not a file)");
  return file;
}

int nrrdTypeSize(const std::string& path, std::string type) {
  type = lower(type);
  for (const char* t :
       {"signed char", "int8", "int8_t", "uchar", "unsigned char", "uint8", "uint8_t"})
    if (type == t) return 1;
  for (const char* t :
       {"short", "short int", "signed short", "signed short int", "int16", "int16_t", "ushort",
        "unsigned short", "unsigned short int", "uint16", "uint16_t"})
    if (type == t) return 2;
  for (const char* t : {"int", "signed int", "int32", "int32_t", "uint", "unsigned int", "uint32",
                        "uint32_t", "float"})
    if (type == t) return 4;
  for (const char* t : {"double", "longlong", "long long", "long long int", "signed long long",
                        "signed long long int", "int64", "int64_t", "ulonglong",
                        "unsigned long long", "unsigned long long int", "uint64", "uint64_t"})
    if (type == t) return 8;
  throw inputError(path, 0, "field 'type': unknown NRRD type '" + type + "'");
}

void checkNrrd(const std::string& path) {
  const TextHeader header = readTextHeader(path, true);
  const auto& k = header.keys;
  auto get = [&](const char* key) {
    const auto it = k.find(key);
    return it == k.end() ? std::string() : it->second;
  };
  if (!k.count("sizes")) throw inputError(path, 0, "field 'sizes': missing");
  if (!k.count("type")) throw inputError(path, 0, "field 'type': missing");
  const std::vector<std::int64_t> dims = integers(path, "sizes", get("sizes"));
  const std::vector<std::int64_t> dimension = integers(path, "dimension", get("dimension"));
  if (dimension.size() != 1 || dimension[0] != std::int64_t(dims.size()))
    throw inputError(path, 0,
                     "field 'dimension': '" + get("dimension") + "' does not match 'sizes' (" +
                         std::to_string(dims.size()) + " numbers)");
  checkDims(path, "sizes", dims);
  const int typeSize = nrrdTypeSize(path, get("type"));
  checkSize(path, "sizes", dims, typeSize);
  const std::string encoding = lower(get("encoding"));
  const bool raw = encoding == "raw",
             text = encoding == "ascii" || encoding == "text" || encoding == "txt";
  const bool gzip = encoding == "gzip" || encoding == "gz";
  if (!raw && !text && !gzip)
    throw inputError(path, 0,
                     "field 'encoding': '" + get("encoding") + "' (use raw, gzip or ascii)");
  // Both spellings at once: VTK's reader takes two data files and SEGVs (fuzz).
  if (k.count("data file") && k.count("datafile"))
    throw inputError(path, 0, "fields 'data file' and 'datafile': one data file, named once");
  const char* fileKey = k.count("datafile") ? "datafile" : "data file";
  const bool detached = k.count(fileKey) > 0;
  const fs::path data = detached ? dataFile(path, fileKey, get(fileKey)) : fs::path(path);
  if (!raw) return;
  std::int64_t skip = 0;
  if (k.count("byte skip")) {
    const auto s = integers(path, "byte skip", get("byte skip"));
    if (s.size() != 1 || s[0] < 0)
      throw inputError(path, 0, "field 'byte skip': '" + get("byte skip") + "'");
    skip = s[0];
  }
  double voxels = 1;
  for (std::int64_t d : dims) voxels *= double(d);
  const double have =
      double(fs::file_size(data)) - (detached ? 0.0 : double(header.bytes)) - double(skip);
  if (have < voxels * typeSize)
    throw inputError(
        path, 0,
        "truncated NRRD: 'sizes' need " + std::to_string(std::int64_t(voxels * typeSize)) +
            " bytes of data, there are " + std::to_string(std::int64_t(std::max(have, 0.0))));
}

int metaTypeSize(const std::string& path, const std::string& type) {
  static const std::map<std::string, int> sizes = {
      {"MET_CHAR", 1},  {"MET_UCHAR", 1},  {"MET_SHORT", 2},     {"MET_USHORT", 2},
      {"MET_INT", 4},   {"MET_UINT", 4},   {"MET_LONG", 4},      {"MET_ULONG", 4},
      {"MET_FLOAT", 4}, {"MET_DOUBLE", 8}, {"MET_LONG_LONG", 8}, {"MET_ULONG_LONG", 8}};
  const auto it = sizes.find(type);
  if (it == sizes.end())
    throw inputError(path, 0, "field 'ElementType': unknown type '" + type + "'");
  return it->second;
}

void checkMetaImage(const std::string& path) {
  const TextHeader header = readTextHeader(path, false);
  const auto& k = header.keys;
  auto get = [&](const char* key) {
    const auto it = k.find(key);
    return it == k.end() ? std::string() : it->second;
  };
  for (const char* key : {"ndims", "dimsize", "elementtype", "elementdatafile"})
    if (!k.count(key)) throw inputError(path, 0, std::string("field '") + key + "': missing");
  const std::vector<std::int64_t> dims = integers(path, "DimSize", get("dimsize"));
  const std::vector<std::int64_t> ndims = integers(path, "NDims", get("ndims"));
  if (ndims.size() != 1 || ndims[0] != std::int64_t(dims.size()))
    throw inputError(path, 0,
                     "field 'NDims': '" + get("ndims") + "' does not match 'DimSize' (" +
                         std::to_string(dims.size()) + " numbers)");
  checkDims(path, "DimSize", dims);
  int channels = 1;
  if (k.count("elementnumberofchannels")) {
    const auto c = integers(path, "ElementNumberOfChannels", get("elementnumberofchannels"));
    if (c.size() != 1 || c[0] < 1 || c[0] > 4)
      throw inputError(path, 0,
                       "field 'ElementNumberOfChannels': '" + get("elementnumberofchannels") + "'");
    channels = int(c[0]);
  }
  const int typeSize = metaTypeSize(path, get("elementtype")) * channels;
  checkSize(path, "DimSize", dims, typeSize);
  const std::string file = get("elementdatafile");
  // MetaIO knows three spellings; "LOcAL" is a file name to it (fuzz: it then
  // leaked the stream it opened for that file).
  const bool local = file == "LOCAL" || file == "Local" || file == "local";
  const fs::path data = local ? fs::path(path) : dataFile(path, "ElementDataFile", file);
  const std::string compressed = lower(get("compresseddata"));
  if (compressed == "true") return;
  std::int64_t skip = 0;
  if (k.count("headersize")) {
    const auto s = integers(path, "HeaderSize", get("headersize"));
    if (s.size() != 1 || s[0] < -1)
      throw inputError(path, 0, "field 'HeaderSize': '" + get("headersize") + "'");
    skip = std::max<std::int64_t>(s[0], 0);
  }
  double voxels = 1;
  for (std::int64_t d : dims) voxels *= double(d);
  const double have =
      double(fs::file_size(data)) - (local ? double(header.bytes) : 0.0) - double(skip);
  if (have < voxels * typeSize)
    throw inputError(
        path, 0,
        "truncated MetaImage: 'DimSize' needs " + std::to_string(std::int64_t(voxels * typeSize)) +
            " bytes of data, there are " + std::to_string(std::int64_t(std::max(have, 0.0))));
}

}  // namespace

void checkCtHeader(const std::string& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec))
    return;              // DICOM directories: walked file by file (dicom_preflight)
  checkInputFile(path);  // a FIFO would block VTK's reader
  const std::string p = lower(path);
  if (endsWith(p, ".nii")) checkNifti(path, false);
  if (endsWith(p, ".nii.gz")) checkNifti(path, true);
  if (endsWith(p, ".nrrd") || endsWith(p, ".nhdr")) checkNrrd(path);
  if (endsWith(p, ".mha") || endsWith(p, ".mhd")) checkMetaImage(path);
}

}  // namespace endoguide
