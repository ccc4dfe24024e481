#include "model/ct/dicom_preflight.h"

#include <fcntl.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <vector>

#include "model/base/error.h"
#include "model/base/input_file.h"
#include "model/base/resource_limits.h"

namespace endoguide {

namespace {

constexpr std::uint32_t kUndefined = 0xffffffff;
constexpr std::size_t kPreamble = 128;  // bytes before "DICM"

// The bytes a walk reads: a file (pread) or an inflated data set.
class Bytes {
 public:
  virtual ~Bytes() = default;
  virtual std::uint64_t size() const = 0;
  virtual bool read(std::uint64_t offset, void* out, std::size_t n) const = 0;
};

class FileBytes : public Bytes {
 public:
  explicit FileBytes(const std::string& path) : fd_(::open(path.c_str(), O_RDONLY | O_CLOEXEC)) {
    if (fd_ >= 0) size_ = std::uint64_t(std::max<off_t>(0, ::lseek(fd_, 0, SEEK_END)));
  }
  ~FileBytes() override {
    if (fd_ >= 0) ::close(fd_);
  }
  FileBytes(const FileBytes&) = delete;
  FileBytes& operator=(const FileBytes&) = delete;
  bool open() const { return fd_ >= 0; }
  std::uint64_t size() const override { return size_; }
  bool read(std::uint64_t offset, void* out, std::size_t n) const override {
    return offset + n <= size_ && ::pread(fd_, out, n, off_t(offset)) == ssize_t(n);
  }

 private:
  int fd_;
  std::uint64_t size_ = 0;
};

class MemoryBytes : public Bytes {
 public:
  explicit MemoryBytes(std::vector<unsigned char> data) : data_(std::move(data)) {}
  std::uint64_t size() const override { return data_.size(); }
  bool read(std::uint64_t offset, void* out, std::size_t n) const override {
    if (offset + n > data_.size()) return false;
    std::memcpy(out, data_.data() + offset, n);
    return true;
  }

 private:
  std::vector<unsigned char> data_;
};

enum class Syntax { kImplicitLittle, kExplicitLittle, kExplicitBig };

bool isUpper(unsigned char c) {
  return c >= 'A' && c <= 'Z';
}

// The VRs of PS3.5 table 6.2-1. GDCM reads any other as a 4-byte length (a
// fuzz input with "NN" made it allocate 2 GB), so they are refused.
bool knownVr(const char vr[2]) {
  static const char* const kVrs[] = {"AE", "AS", "AT", "CS", "DA", "DS", "DT", "FL", "FD",
                                     "IS", "LO", "LT", "OB", "OD", "OF", "OL", "OV", "OW",
                                     "PN", "SH", "SL", "SQ", "SS", "ST", "SV", "TM", "UC",
                                     "UI", "UL", "UN", "UR", "US", "UT", "UV"};
  for (const char* k : kVrs)
    if (vr[0] == k[0] && vr[1] == k[1]) return true;
  return false;
}

// VRs with a 2-byte reserved field and a 4-byte length (PS3.5 7.1.2).
bool longForm(const char vr[2]) {
  static const char* const kLong[] = {"OB", "OD", "OF", "OL", "OV", "OW", "SQ",
                                      "SV", "UC", "UN", "UR", "UT", "UV"};
  for (const char* l : kLong)
    if (vr[0] == l[0] && vr[1] == l[1]) return true;
  return false;
}

// A sequence or item being walked: where it ends, or undefined (delimited).
struct Container {
  std::uint64_t end;  // byte offset one past its value; UINT64_MAX if delimited
  bool item;          // an item (FFFE,E000) rather than a sequence
  bool fragments;     // encapsulated pixel data: items hold raw bytes
  Syntax syntax;      // of its elements (an undefined-length UN nests implicit LE)
};

class Walk {
 public:
  Walk(const Bytes& bytes, const std::string& path) : bytes_(bytes), path_(path) {}

  // Walks the data set from `start` to the end; InputError on a lie.
  void run(std::uint64_t start, Syntax syntax) {
    open_.assign(1, Container{bytes_.size(), false, false, syntax});
    // A delimited sequence cut off by the end of the file is GDCM's to judge.
    std::uint64_t pos = start;
    while (closeEnded(pos), pos + 8 <= std::min(open_.back().end, bytes_.size()))
      pos = element(pos);
    // But not 1-7 stray bytes: GDCM asserts (abort) on a partial element header (fuzz).
    if (pos < bytes_.size() && bytes_.size() - pos < 8)
      throw inputError(path_, 0,
                       "DICOM file ends inside an element header at byte " + std::to_string(pos));
  }

  // Walks group 0002 (explicit little endian) from `pos`; returns where it
  // ends and the transfer syntax UID.
  std::uint64_t meta(std::uint64_t pos, std::string& transferSyntax) {
    bool first = true;
    for (unsigned char h[8];; first = false) {
      // GDCM asserts (abort) when the file ends in or right after the meta
      // group: at least one element header must follow it (fuzz, session 4).
      if (!bytes_.read(pos, h, 8))
        throw inputError(path_, 0,
                         "DICOM file meta information cut short at byte " + std::to_string(pos) +
                             " (no data set after it)");
      // PS3.10 7.1: group 0002 follows "DICM". Without it GDCM guesses the byte
      // order: a 498-byte file whose first tag read (0250,0000) big endian made it
      // allocate 1.6 GB for an OL value (fuzz, session 7).
      if (first && u16(h, false) != 0x0002)
        fail(pos, h, "no file meta information (group 0002) after the DICM prefix");
      if (u16(h, false) != 0x0002) break;
      // PS3.10 7.1: the meta group is explicit VR. GDCM reads a bad VR there
      // some other way and allocated 775 MB for a 588-byte file (fuzz).
      const char vr[2] = {char(h[4]), char(h[5])};
      if (!knownVr(vr))
        fail(pos, h, "no valid VR in the file meta information (it must be explicit VR)");
      std::uint64_t header = 8, length = u16(h + 6, false);
      if (longForm(vr)) {
        unsigned char l[4];
        if (!bytes_.read(pos + 8, l, 4)) fail(pos, h, "truncated");
        header = 12, length = u32(l, false);
      }
      fits(pos, h, header, length, bytes_.size());
      if (u16(h + 2, false) == 0x0010 && length < 256) {
        std::vector<char> uid(length);
        bytes_.read(pos + header, uid.data(), length);
        transferSyntax.assign(uid.begin(), uid.end());
        while (!transferSyntax.empty() &&
               (transferSyntax.back() == '\0' || transferSyntax.back() == ' '))
          transferSyntax.pop_back();
      }
      pos += header + length;
    }
    return pos;
  }

 private:
  static std::uint32_t u16(const unsigned char* p, bool big) {
    return big ? std::uint32_t(p[0]) << 8 | p[1] : std::uint32_t(p[1]) << 8 | p[0];
  }
  static std::uint32_t u32(const unsigned char* p, bool big) {
    return big ? u16(p, true) << 16 | u16(p + 2, true) : u16(p + 2, false) << 16 | u16(p, false);
  }

  [[noreturn]] void fail(std::uint64_t pos, const unsigned char* h, const std::string& why) const {
    const bool big = open_.empty() ? false : open_.back().syntax == Syntax::kExplicitBig;
    char text[160];
    std::snprintf(text, sizeof text, "DICOM element (%04x,%04x) at byte %llu: ", u16(h, big),
                  u16(h + 2, big), static_cast<unsigned long long>(pos));
    throw inputError(path_, 0, text + why);
  }

  // A defined length must fit in the file and in every enclosing container.
  void fits(std::uint64_t pos, const unsigned char* h, std::uint64_t header, std::uint64_t length,
            std::uint64_t end) const {
    const std::uint64_t value = pos + header;
    if (value > end || length > end - value)
      fail(pos, h,
           "length " + std::to_string(length) + " is more than the " +
               std::to_string(value > end ? 0 : end - value) + " bytes left");
  }

  void push(std::uint64_t pos, const unsigned char* h, Container c) {
    if (int(open_.size()) > 2 * kMaxDicomNesting)
      fail(pos, h, "sequences nested deeper than " + std::to_string(kMaxDicomNesting));
    open_.push_back(c);
  }

  // Closes the defined-length containers that end at `pos`.
  void closeEnded(std::uint64_t pos) {
    while (open_.size() > 1 && open_.back().end != UINT64_MAX && pos >= open_.back().end)
      open_.pop_back();
  }

  // One element at `pos`; returns the offset of the next one.
  std::uint64_t element(std::uint64_t pos) {
    const Container& in = open_.back();
    const bool big = in.syntax == Syntax::kExplicitBig;
    unsigned char h[12];
    if (!bytes_.read(pos, h, 8)) fail(pos, h, "truncated");
    const std::uint32_t group = u16(h, big), elem = u16(h + 2, big);
    if (group != 0x0002 && group != 0xfffe) sawDataSet_ = true;
    const std::uint64_t end = in.end == UINT64_MAX ? bytes_.size() : in.end;
    if (group == 0xfffe) return delimiter(pos, h, elem, u32(h + 4, big), end);
    if (in.fragments) fail(pos, h, "not an item inside encapsulated pixel data");
    const char vr[2] = {char(h[4]), char(h[5])};
    std::uint64_t header = 8, length = u32(h + 4, big);
    bool sequence = false, encapsulated = false;
    Syntax nested = in.syntax;
    if (in.syntax != Syntax::kImplicitLittle) {
      if (!isUpper(h[4]) || !isUpper(h[5])) {
        open_.back().syntax = Syntax::kImplicitLittle;  // as GDCM: an implicit file mislabelled
        return pos;
      }
      if (!knownVr(vr)) fail(pos, h, std::string("unknown VR '") + vr[0] + vr[1] + "'");
      length = u16(h + 6, big);
      if (longForm(vr)) {
        if (!bytes_.read(pos + 8, h + 8, 4)) fail(pos, h, "truncated");
        header = 12, length = u32(h + 8, big);
      }
      sequence = vr[0] == 'S' && vr[1] == 'Q';
      if (vr[0] == 'U' && vr[1] == 'N' && length == kUndefined)
        sequence = true, nested = Syntax::kImplicitLittle;  // PS3.5 6.2.2
      encapsulated = vr[0] == 'O' && (vr[1] == 'B' || vr[1] == 'W');
    } else {
      encapsulated = group == 0x7fe0;
      sequence = !encapsulated && (length == kUndefined || startsItem(pos + 8, big));
    }
    if (length == kUndefined) {
      // GDCM asserts (abort) on a delimited meta element (fuzz).
      if (group == 0x0002) fail(pos, h, "undefined length in the file meta group");
      if (!sequence && !encapsulated)
        fail(pos, h, "undefined length on a value that cannot have one");
      push(pos, h, Container{UINT64_MAX, false, encapsulated && !sequence, nested});
      return pos + header;
    }
    fits(pos, h, header, length, end);
    if (!sequence) return pos + header + length;
    push(pos, h, Container{pos + header + length, false, false, nested});
    return pos + header;
  }

  bool startsItem(std::uint64_t pos, bool big) const {
    unsigned char t[4];
    return bytes_.read(pos, t, 4) && u16(t, big) == 0xfffe && u16(t + 2, big) == 0xe000;
  }

  // Items and delimiters (FFFE,xxxx): always tag + 4-byte length.
  std::uint64_t delimiter(std::uint64_t pos, const unsigned char* h, std::uint32_t elem,
                          std::uint32_t length, std::uint64_t end) {
    const Container in = open_.back();
    if (elem == 0xe000) {  // an item: raw bytes in pixel data, else a data set
      if (in.fragments || length != kUndefined) fits(pos, h, 8, length, end);
      if (in.fragments) return pos + 8 + length;
      push(pos, h,
           Container{length == kUndefined ? UINT64_MAX : pos + 8 + length, true, false, in.syntax});
      return pos + 8;
    }
    if (elem == 0xe00d && in.item && in.end == UINT64_MAX) open_.pop_back();
    if (elem == 0xe0dd) {  // closes the delimited sequence (and an item left open in it)
      while (open_.size() > 1 && open_.back().item) open_.pop_back();
      if (open_.size() > 1 && open_.back().end == UINT64_MAX) open_.pop_back();
    }
    return pos + 8;
  }

  const Bytes& bytes_;
  const std::string& path_;
  std::vector<Container> open_;

 public:
  bool sawDataSet_ = false;  // an element outside the meta group was walked
};

// The raw-deflated data set from `start`, inflated; refused above the memory budget.
std::vector<unsigned char> inflated(const FileBytes& file, std::uint64_t start,
                                    const std::string& path) {
  std::vector<unsigned char> in(file.size() - start), out;
  file.read(start, in.data(), in.size());
  z_stream z{};
  if (inflateInit2(&z, -MAX_WBITS) != Z_OK) throw inputError(path, 0, "cannot inflate");
  z.next_in = in.data();
  z.avail_in = uInt(in.size());
  int status = Z_OK;
  while (status == Z_OK) {
    const std::size_t done = out.size();
    checkMemory(path, "deflated DICOM data set", "inflated", double(done + (1 << 20)));
    out.resize(done + (1 << 20));
    z.next_out = out.data() + done;
    z.avail_out = 1 << 20;
    status = inflate(&z, Z_NO_FLUSH);
    out.resize(done + (1 << 20) - z.avail_out);
  }
  inflateEnd(&z);
  if (status != Z_STREAM_END) throw inputError(path, 0, "deflated DICOM data set: corrupt");
  return out;
}

}  // namespace

bool checkDicomFile(const std::string& path) {
  if (!isRegularFile(path)) return false;  // opening a FIFO would block
  const FileBytes file(path);
  if (!file.open()) return false;  // GDCM's scanner cannot read it either
  char magic[4] = {};
  const bool part10 = file.read(kPreamble, magic, 4) && std::memcmp(magic, "DICM", 4) == 0;
  Walk walk(file, path);
  if (!part10) {
    // A bare data set (no preamble): GDCM reads those too. Guess as it does;
    // a file that makes no sense that way is not DICOM.
    unsigned char h[6];
    if (!file.read(0, h, 6) || !(h[0] == 0x08 || h[0] == 0x02) || h[1] != 0) return false;
    try {
      walk.run(0,
               isUpper(h[4]) && isUpper(h[5]) ? Syntax::kExplicitLittle : Syntax::kImplicitLittle);
    } catch (const InputError&) {
      return false;
    }
    // Meta elements only: GDCM asserts (abort) reading on past them (fuzz).
    return walk.sawDataSet_;
  }
  std::string syntax;
  const std::uint64_t data = walk.meta(kPreamble + 4, syntax);
  if (syntax == "1.2.840.10008.1.2.1.99") {  // deflated explicit little endian
    const MemoryBytes set(inflated(file, data, path));
    Walk(set, path).run(0, Syntax::kExplicitLittle);
    return true;
  }
  walk.run(data, syntax == "1.2.840.10008.1.2"     ? Syntax::kImplicitLittle
                 : syntax == "1.2.840.10008.1.2.2" ? Syntax::kExplicitBig
                                                   : Syntax::kExplicitLittle);
  return true;
}

std::string dicomTransferSyntax(const std::string& path) {
  if (!isRegularFile(path)) return "";
  const FileBytes file(path);
  char magic[4] = {};
  if (!file.open() || !file.read(kPreamble, magic, 4) || std::memcmp(magic, "DICM", 4) != 0)
    return "";
  std::string syntax;
  try {
    Walk(file, path).meta(kPreamble + 4, syntax);
  } catch (const InputError&) {
    return "";
  }
  return syntax;
}

}  // namespace endoguide
