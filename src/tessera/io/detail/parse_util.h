// Private helpers shared by the mesh readers/writers: number parsing with std::from_chars (no locale, no
// iostreams), whitespace skipping, error messages with a line number (text) or byte offset (binary), and
// shortest round-trip float formatting with std::to_chars.
//
// Line numbers are not tracked while parsing: an error computes the line of its position by counting '\n'
// from the start of the buffer, so the hot loops pay nothing for good messages.
#pragma once

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <span>
#include <string>
#include <string_view>
#include <system_error>

#include <fmt/format.h>

#include "tessera/core/mesh.h"
#include "tessera/core/result.h"

namespace tessera::io::detail {

// Largest vertex count / corner count a Mesh can hold (ids are uint32 with kInvalid reserved; CSR offsets are
// uint32).
inline constexpr std::uint64_t kMaxVertices = std::numeric_limits<std::uint32_t>::max() - 1;
inline constexpr std::uint64_t kMaxCorners = std::numeric_limits<std::uint32_t>::max() - 1;

// Horizontal whitespace (a line ends at '\n'; '\r' before it is treated as whitespace, so CRLF works).
inline bool is_hspace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }
inline bool is_space(char c) { return is_hspace(c) || c == '\n'; }

inline const char* skip_hspace(const char* p, const char* end) {
  while (p < end && is_hspace(*p)) ++p;
  return p;
}
inline const char* skip_space(const char* p, const char* end) {
  while (p < end && is_space(*p)) ++p;
  return p;
}
// Returns the position just after the next '\n' (or end).
inline const char* skip_line(const char* p, const char* end) {
  const void* nl = std::memchr(p, '\n', static_cast<std::size_t>(end - p));
  return nl ? static_cast<const char*>(nl) + 1 : end;
}
// True when p is at the end of a token (end of input, whitespace, or a comment start when hash_comments).
inline bool at_token_end(const char* p, const char* end, bool hash_comments = false) {
  return p == end || is_space(*p) || (hash_comments && *p == '#');
}

inline std::size_t line_of(const char* begin, const char* p) {
  return 1 + static_cast<std::size_t>(std::count(begin, p, '\n'));
}

// A short printable excerpt of the token at p (for "found 'xyz'" in messages).
inline std::string excerpt(const char* p, const char* end) {
  std::string s;
  while (p < end && !is_space(*p) && s.size() < 24) {
    const auto c = static_cast<unsigned char>(*p++);
    if (c >= 0x20 && c < 0x7f) s += static_cast<char>(c);
    else s += fmt::format("\\x{:02x}", c);
  }
  return s;
}
inline std::string found(const char* p, const char* end) {
  if (p >= end) return "end of file";
  if (*p == '\n') return "end of line";
  return "'" + excerpt(p, end) + "'";
}

inline Error text_error(ErrorCode code, std::string_view name, const char* begin, const char* p,
                        std::string_view msg) {
  return make_error(code, fmt::format("{}:{}: {}", name, line_of(begin, p), msg));
}
inline Error byte_error(ErrorCode code, std::string_view name, std::uint64_t offset, std::string_view msg) {
  return make_error(code, fmt::format("{}: byte {}: {}", name, offset, msg));
}

// Parses a decimal float at p (no leading whitespace skipped). Accepts a leading '+'. Values beyond the float
// range become +-inf (callers reject non-finite values), values below it round to 0 / subnormals. On success
// advances p past the number.
inline bool parse_float(const char*& p, const char* end, float& out) {
  const char* q = p;
  if (q < end && *q == '+') {
    ++q;
    if (q < end && *q == '-') return false;
  }
  auto r = std::from_chars(q, end, out);
  if (r.ec == std::errc()) {
    p = r.ptr;
    return true;
  }
  if (r.ec == std::errc::result_out_of_range) {
    double d = 0;
    auto r2 = std::from_chars(q, end, d);
    if (r2.ec == std::errc()) {
      out = static_cast<float>(d);
    } else if (r2.ec == std::errc::result_out_of_range) {
      // Out of double range: decide overflow vs underflow by the exponent sign.
      const char* e = q;
      while (e < r2.ptr && *e != 'e' && *e != 'E') ++e;
      const bool underflow = e + 1 < r2.ptr && e[1] == '-';
      const bool neg = *q == '-';
      out = underflow ? (neg ? -0.0f : 0.0f)
                      : (neg ? -std::numeric_limits<float>::infinity() : std::numeric_limits<float>::infinity());
    } else {
      return false;
    }
    p = r.ptr;
    return true;
  }
  return false;
}

inline bool parse_double(const char*& p, const char* end, double& out) {
  const char* q = p;
  if (q < end && *q == '+') {
    ++q;
    if (q < end && *q == '-') return false;
  }
  auto r = std::from_chars(q, end, out);
  if (r.ec == std::errc()) {
    p = r.ptr;
    return true;
  }
  if (r.ec == std::errc::result_out_of_range) {
    out = std::numeric_limits<double>::infinity();
    p = r.ptr;
    return true;
  }
  return false;
}

// Signed / unsigned decimal integers (leading '+' accepted). Fails on overflow.
inline bool parse_int(const char*& p, const char* end, std::int64_t& out) {
  const char* q = p;
  if (q < end && *q == '+') {
    ++q;
    if (q < end && *q == '-') return false;
  }
  auto r = std::from_chars(q, end, out);
  if (r.ec != std::errc()) return false;
  p = r.ptr;
  return true;
}
inline bool parse_uint(const char*& p, const char* end, std::uint64_t& out) {
  const char* q = p;
  if (q < end && *q == '+') ++q;
  if (q == end || *q < '0' || *q > '9') return false;
  auto r = std::from_chars(q, end, out);
  if (r.ec != std::errc()) return false;
  p = r.ptr;
  return true;
}

// Case-sensitive keyword match of a whole token at p.
inline bool token_is(const char* p, const char* end, std::string_view kw) {
  return static_cast<std::size_t>(end - p) >= kw.size() && std::memcmp(p, kw.data(), kw.size()) == 0 &&
         at_token_end(p + kw.size(), end);
}

// --- output ---------------------------------------------------------------------------------------------------

// Appends to a std::string through a raw pointer (amortised growth, no per-call bounds bookkeeping beyond
// reserve()).
class TextOut {
 public:
  explicit TextOut(std::string& s) : s_(s) {}
  void reserve_more(std::size_t n) {
    if (s_.capacity() - s_.size() < n) s_.reserve(std::max(s_.size() + n, 2 * s_.capacity()));
  }
  void put(std::string_view v) { s_.append(v); }
  void put(char c) { s_.push_back(c); }
  // Shortest representation that parses back to the identical float.
  void put_float(float f) {
    char buf[32];
    auto r = std::to_chars(buf, buf + sizeof buf, f);
    s_.append(buf, r.ptr);
  }
  void put_uint(std::uint64_t v) {
    char buf[24];
    auto r = std::to_chars(buf, buf + sizeof buf, v);
    s_.append(buf, r.ptr);
  }

 private:
  std::string& s_;
};

// Little-endian binary appends.
template <class T>
inline void put_le(std::string& s, T v) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  if constexpr (std::endian::native == std::endian::big) std::reverse(b, b + sizeof(T));
  s.append(reinterpret_cast<const char*>(b), sizeof(T));
}

template <class T>
inline T load_le(const std::uint8_t* p) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, p, sizeof(T));
  if constexpr (std::endian::native == std::endian::big) std::reverse(b, b + sizeof(T));
  T v;
  std::memcpy(&v, b, sizeof(T));
  return v;
}
template <class T>
inline T load_be(const std::uint8_t* p) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, p, sizeof(T));
  if constexpr (std::endian::native == std::endian::little) std::reverse(b, b + sizeof(T));
  T v;
  std::memcpy(&v, b, sizeof(T));
  return v;
}

}  // namespace tessera::io::detail
