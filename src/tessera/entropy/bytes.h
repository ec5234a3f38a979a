// Byte-level I/O for container headers: little-endian fixed-width fields and LEB128 varints, plus CRC-32 and
// CRC-16.
//
// ByteReader never reads outside its span: every read returns false (and leaves the output untouched) when the
// remaining bytes do not suffice, so callers map that to ErrorCode::kTruncated.
#pragma once

#include <cstdint>
#include <cstring>
#include <span>
#include <string>

namespace tessera::entropy {

// CRC-32 (IEEE 802.3 polynomial 0xEDB88320, reflected), as used by zlib/PNG. `crc` chains calls: pass the
// previous result (0 to start).
std::uint32_t crc32(const void* data, std::size_t size, std::uint32_t crc = 0);
// CRC-16/CCITT-FALSE (polynomial 0x1021, initial value 0xFFFF, not reflected, no final xor; check value 0x29B1
// for "123456789"), bitwise: it guards the progressive stream's small LOD records (<= 256 bytes).
std::uint16_t crc16_ccitt(const void* data, std::size_t size);

class ByteWriter {
 public:
  explicit ByteWriter(std::string& out) : out_(out) {}
  void u8(std::uint8_t v) { out_.push_back(static_cast<char>(v)); }
  void u16(std::uint16_t v) { for (int i = 0; i < 2; ++i) u8(static_cast<std::uint8_t>(v >> (8 * i))); }
  void u32(std::uint32_t v) { for (int i = 0; i < 4; ++i) u8(static_cast<std::uint8_t>(v >> (8 * i))); }
  void f32(float f) {
    std::uint32_t v;
    std::memcpy(&v, &f, 4);
    u32(v);
  }
  void varint(std::uint64_t v) {
    while (v >= 0x80) {
      u8(static_cast<std::uint8_t>(v | 0x80));
      v >>= 7;
    }
    u8(static_cast<std::uint8_t>(v));
  }

 private:
  std::string& out_;
};

class ByteReader {
 public:
  explicit ByteReader(std::span<const std::uint8_t> s) : s_(s) {}
  std::size_t offset() const { return pos_; }
  std::size_t remaining() const { return s_.size() - pos_; }
  bool u8(std::uint8_t& v) {
    if (remaining() < 1) return false;
    v = s_[pos_++];
    return true;
  }
  bool u16(std::uint16_t& v) {
    if (remaining() < 2) return false;
    v = static_cast<std::uint16_t>(s_[pos_] | (s_[pos_ + 1] << 8));
    pos_ += 2;
    return true;
  }
  bool u32(std::uint32_t& v) {
    if (remaining() < 4) return false;
    v = 0;
    for (int i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(s_[pos_ + i]) << (8 * i);
    pos_ += 4;
    return true;
  }
  bool f32(float& f) {
    std::uint32_t v;
    if (!u32(v)) return false;
    std::memcpy(&f, &v, 4);
    return true;
  }
  // LEB128 as ByteWriter::varint writes it. False (position unchanged) if the bytes end first or the value
  // does not fit in 64 bits (more than 10 bytes, or high bits set in the 10th).
  bool varint(std::uint64_t& v) {
    std::uint64_t x = 0;
    std::size_t p = pos_;
    for (int shift = 0; shift < 64; shift += 7) {
      if (p >= s_.size()) return false;
      const std::uint8_t b = s_[p++];
      if (shift == 63 && (b & 0x7E)) return false;
      x |= static_cast<std::uint64_t>(b & 0x7F) << shift;
      if (!(b & 0x80)) {
        v = x;
        pos_ = p;
        return true;
      }
    }
    return false;
  }

 private:
  std::span<const std::uint8_t> s_;
  std::size_t pos_ = 0;
};

}  // namespace tessera::entropy
