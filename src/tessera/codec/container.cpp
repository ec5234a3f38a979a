// .tess container writer and validating parser (layout in docs/format.md). The parser checks every field
// before use: the section table must describe exactly the bytes that follow it, ids must be distinct, and the
// CRC-32 (Sarwate's table method, entropy/crc32.cpp) covers every byte of the file except the CRC field.
#include "tessera/codec/container.h"

#include <cmath>
#include <cstring>

#include <fmt/format.h>

#include "tessera/entropy/bytes.h"

namespace tessera::codec {
namespace {

constexpr char kMagic[4] = {'T', 'E', 'S', 'S'};
constexpr std::size_t kCrcOffset = 36;

std::uint32_t file_crc(std::span<const std::uint8_t> b) {
  std::uint32_t c = entropy::crc32(b.data(), kCrcOffset);
  return entropy::crc32(b.data() + kCrcOffset + 4, b.size() - kCrcOffset - 4, c);
}

}  // namespace

std::string write_container(const ContainerHeader& h, std::span<const SectionInput> sections) {
  std::string out;
  entropy::ByteWriter w(out);
  for (char c : kMagic) w.u8(static_cast<std::uint8_t>(c));
  w.u8(h.version);
  w.u8(h.codec);
  w.u16(h.flags);
  w.u32(h.num_vertices);
  w.u32(h.num_faces);
  w.u8(h.bits);
  w.u8(static_cast<std::uint8_t>(sections.size()));
  w.u16(0);
  w.f32(h.origin.x);
  w.f32(h.origin.y);
  w.f32(h.origin.z);
  w.f32(h.side);
  w.u32(0);  // CRC, patched below
  for (const auto& s : sections) {
    w.u8(s.id);
    w.u8(0), w.u8(0), w.u8(0);
    w.u32(static_cast<std::uint32_t>(s.bytes.size()));
  }
  for (const auto& s : sections) out.append(s.bytes);
  const std::uint32_t crc =
      file_crc({reinterpret_cast<const std::uint8_t*>(out.data()), out.size()});
  for (int i = 0; i < 4; ++i) out[kCrcOffset + i] = static_cast<char>(static_cast<std::uint8_t>(crc >> (8 * i)));
  return out;
}

Result<ParsedContainer> parse_container(std::span<const std::uint8_t> bytes, bool verify_checksum) {
  ParsedContainer pc;
  entropy::ByteReader r(bytes);
  if (bytes.size() < 4 || std::memcmp(bytes.data(), kMagic, 4) != 0)
    return make_error(ErrorCode::kParse, "not a .tess file (bad magic)");
  if (bytes.size() < kFixedHeaderBytes)
    return make_error(ErrorCode::kTruncated, fmt::format("header: {} bytes, need {}", bytes.size(), kFixedHeaderBytes));
  std::uint8_t m, nsec, bits;
  std::uint16_t reserved;
  std::uint32_t crc;
  auto& h = pc.header;
  (void)r.u8(m), (void)r.u8(m), (void)r.u8(m), (void)r.u8(m);
  (void)r.u8(h.version);
  (void)r.u8(h.codec);
  (void)r.u16(h.flags);
  (void)r.u32(h.num_vertices);
  (void)r.u32(h.num_faces);
  (void)r.u8(bits);
  (void)r.u8(nsec);
  (void)r.u16(reserved);
  (void)r.f32(h.origin.x);
  (void)r.f32(h.origin.y);
  (void)r.f32(h.origin.z);
  (void)r.f32(h.side);
  (void)r.u32(crc);
  h.bits = bits;
  if (h.version != kFormatVersion)
    return make_error(ErrorCode::kUnsupported, fmt::format("header byte 4: format version {} (this build reads {})",
                                                           h.version, kFormatVersion));
  if (h.codec < 1 || h.codec > kMaxCodecId)
    return make_error(ErrorCode::kUnsupported, fmt::format("header byte 5: unknown codec id {}", h.codec));
  if (h.flags != 0) return make_error(ErrorCode::kUnsupported, fmt::format("header byte 6: unknown flags {:#x}", h.flags));
  if (bits < 1 || bits > 24) return make_error(ErrorCode::kCorrupt, fmt::format("header byte 16: bits {} not in 1..24", bits));
  if (nsec > kMaxSections) return make_error(ErrorCode::kCorrupt, fmt::format("header byte 17: {} sections", nsec));
  if (reserved != 0) return make_error(ErrorCode::kCorrupt, "header byte 18: reserved field is not zero");
  if (!is_finite(h.origin) || !std::isfinite(h.side) || h.side < 0)
    return make_error(ErrorCode::kCorrupt, "header byte 20: origin/side not finite");
  const std::size_t table_end = kFixedHeaderBytes + kSectionEntryBytes * nsec;
  if (bytes.size() < table_end)
    return make_error(ErrorCode::kTruncated, fmt::format("section table: {} bytes, need {}", bytes.size(), table_end));
  std::uint64_t total = table_end;
  for (std::uint8_t i = 0; i < nsec; ++i) {
    std::uint8_t id = 0, z[3] = {0, 0, 0};
    std::uint32_t size = 0;
    (void)r.u8(id), (void)r.u8(z[0]), (void)r.u8(z[1]), (void)r.u8(z[2]);
    (void)r.u32(size);
    if (z[0] || z[1] || z[2])
      return make_error(ErrorCode::kCorrupt, fmt::format("section table entry {}: reserved bytes not zero", i));
    for (const auto& s : pc.sections)
      if (s.id == id) return make_error(ErrorCode::kCorrupt, fmt::format("section table entry {}: duplicate id {}", i, id));
    if (total + size > bytes.size())
      return make_error(ErrorCode::kTruncated, fmt::format("section {} (id {}): needs bytes up to {}, file has {}", i,
                                                           id, total + size, bytes.size()));
    pc.sections.push_back({id, bytes.subspan(static_cast<std::size_t>(total), size)});
    total += size;
  }
  if (total != bytes.size())
    return make_error(ErrorCode::kCorrupt, fmt::format("{} trailing bytes after the last section", bytes.size() - total));
  if (verify_checksum) {
    const std::uint32_t actual = file_crc(bytes);
    if (actual != crc)
      return make_error(ErrorCode::kCorrupt,
                        fmt::format("header byte 36: CRC-32 mismatch (stored {:08x}, computed {:08x})", crc, actual));
  }
  pc.header_bytes = table_end;
  return pc;
}

}  // namespace tessera::codec
