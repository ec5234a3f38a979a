// CRC-32 (IEEE, reflected polynomial 0xEDB88320), table-driven: slicing-by-8 (Kounavis & Berry, "A Systematic
// Approach to Building High Performance Software-Based CRC Generators", ISCC 2005) over 8-byte blocks, the
// one-byte Sarwate (1988) step for the head and tail. Same values as the bytewise loop; ~4-5x its speed.
// The 8 x 256-entry tables are built at compile time, so there is no global mutable state.
// Also CRC-16/CCITT (bytes.h), bitwise: it only covers records of a few hundred bytes.
#include <array>

#include "tessera/entropy/bytes.h"

namespace tessera::entropy {
namespace {

using Tables = std::array<std::array<std::uint32_t, 256>, 8>;

constexpr Tables make_tables() {
  Tables t{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    t[0][i] = c;
  }
  // t[k][i]: CRC of byte i followed by k zero bytes.
  for (std::size_t k = 1; k < 8; ++k)
    for (std::uint32_t i = 0; i < 256; ++i) t[k][i] = t[0][t[k - 1][i] & 0xFFu] ^ (t[k - 1][i] >> 8);
  return t;
}
constexpr Tables kTables = make_tables();

}  // namespace

std::uint32_t crc32(const void* data, std::size_t size, std::uint32_t crc) {
  const auto* p = static_cast<const std::uint8_t*>(data);
  const auto& t = kTables;
  crc = ~crc;
  std::size_t i = 0;
  for (; i + 8 <= size; i += 8) {
    // Little-endian assembly of the two words from bytes, so the result does not depend on the host order.
    const std::uint32_t lo = crc ^ (static_cast<std::uint32_t>(p[i]) | static_cast<std::uint32_t>(p[i + 1]) << 8 |
                                    static_cast<std::uint32_t>(p[i + 2]) << 16 |
                                    static_cast<std::uint32_t>(p[i + 3]) << 24);
    const std::uint32_t hi = static_cast<std::uint32_t>(p[i + 4]) | static_cast<std::uint32_t>(p[i + 5]) << 8 |
                             static_cast<std::uint32_t>(p[i + 6]) << 16 | static_cast<std::uint32_t>(p[i + 7]) << 24;
    crc = t[7][lo & 0xFFu] ^ t[6][(lo >> 8) & 0xFFu] ^ t[5][(lo >> 16) & 0xFFu] ^ t[4][lo >> 24] ^
          t[3][hi & 0xFFu] ^ t[2][(hi >> 8) & 0xFFu] ^ t[1][(hi >> 16) & 0xFFu] ^ t[0][hi >> 24];
  }
  for (; i < size; ++i) crc = t[0][(crc ^ p[i]) & 0xFFu] ^ (crc >> 8);
  return ~crc;
}

std::uint16_t crc16_ccitt(const void* data, std::size_t size) {
  const auto* p = static_cast<const std::uint8_t*>(data);
  std::uint32_t c = 0xFFFF;
  for (std::size_t i = 0; i < size; ++i) {
    c ^= static_cast<std::uint32_t>(p[i]) << 8;
    for (int b = 0; b < 8; ++b) c = (c & 0x8000u) ? ((c << 1) ^ 0x1021u) & 0xFFFFu : (c << 1) & 0xFFFFu;
  }
  return static_cast<std::uint16_t>(c);
}

}  // namespace tessera::entropy
