#pragma once
// Plain binary records for the caches' files (model/scenario/anatomy_cache,
// render/render_cache): values appended to a string as they are in memory,
// and read back with every read bounded. A cache file is never trusted: a
// read past the end, bad padding or a count larger than what is left throws
// std::runtime_error naming what was wrong, and the caller rebuilds.
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace endoguide {

[[noreturn]] inline void badBytes(const std::string& what) {
  throw std::runtime_error(what);
}

struct ByteWriter {
  std::string s;  // the bytes written so far
  template <class T>
  void pod(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    s.append(reinterpret_cast<const char*>(&v), sizeof v);
  }
  // Zero bytes up to a multiple of 8 (for values read in place).
  void align() { s.append((8 - s.size() % 8) % 8, '\0'); }
  // The count (uint64), then the values: plain ones (Eigen's fixed vectors are, though not
  // trivially copyable to the standard's letter).
  template <class T>
  void array(const T* data, std::size_t n) {
    static_assert(std::is_standard_layout_v<T>);
    pod(std::uint64_t(n));
    if (n > 0) s.append(reinterpret_cast<const char*>(data), n * sizeof(T));
  }
  template <class T>
  void array(const std::vector<T>& v) {
    array(v.data(), v.size());
  }
  void str(const std::string& t) { array(t.data(), t.size()); }
  // 7 bits a byte, the high bit set on all but the last.
  void varint(std::uint64_t v) {
    while (v >= 0x80) {
      s.push_back(char(v | 0x80));
      v >>= 7;
    }
    s.push_back(char(v));
  }
};

struct ByteReader {
  std::string_view s;   // the bytes
  std::size_t pos = 0;  // the next byte to read
  void need(std::uint64_t n) const {
    if (n > s.size() - pos) badBytes("truncated");
  }
  template <class T>
  T pod() {
    static_assert(std::is_trivially_copyable_v<T>);
    need(sizeof(T));
    T v;
    std::memcpy(&v, s.data() + pos, sizeof v);
    pos += sizeof v;
    return v;
  }
  // Skips ByteWriter::align's padding, which must be zeros.
  void align() {
    const std::size_t pad = (8 - pos % 8) % 8;
    need(pad);
    for (std::size_t i = 0; i < pad; ++i)
      if (s[pos + i] != '\0') badBytes("bad padding");
    pos += pad;
  }
  // An array's count, checked against the bytes left; the values start at pos.
  template <class T>
  std::size_t count() {
    const auto n = pod<std::uint64_t>();
    if (n > (s.size() - pos) / sizeof(T)) badBytes("truncated (array)");
    return std::size_t(n);
  }
  template <class T>
  std::vector<T> array() {
    const std::size_t n = count<T>();
    std::vector<T> v(n);
    // An empty vector's data() may be null, and memcpy's source must not be (UBSan).
    if (n > 0) std::memcpy(static_cast<void*>(v.data()), s.data() + pos, n * sizeof(T));
    pos += n * sizeof(T);
    return v;
  }
  std::string str() {
    const std::size_t n = count<char>();
    std::string t(s.substr(pos, n));
    pos += n;
    return t;
  }
  std::uint64_t varint() {
    std::uint64_t v = 0;
    for (int shift = 0; shift < 64; shift += 7) {
      need(1);
      const auto b = static_cast<unsigned char>(s[pos++]);
      v |= std::uint64_t(b & 0x7f) << shift;
      if (!(b & 0x80)) return v;
    }
    badBytes("bad run length");
  }
};

}  // namespace endoguide
