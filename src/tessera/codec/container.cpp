// .tess container writer and validating parser (layout in docs/format.md). The parser checks every field
// before use: the section table must describe exactly the bytes that follow it, ids must be distinct, and the
// CRC-32 (Sarwate's table method, entropy/crc32.cpp) covers every byte of the file except the CRC field.
// Section table (version 3): per section a u8 id and, except for the last section, a LEB128 size; the last
// section takes the rest of the file. 6-7 bytes for the Edgebreaker codec's three sections instead of version
// 2's fixed 8 bytes per entry (24), i.e. -17.5 bytes per file (-0.12 % of the dev corpus total).
// Header (version 6): the counts as varints, the CRC moved next to the codec id, one flags byte, no reserved
// bytes, and the Edgebreaker codec without its empty meta section: 46 -> 36..37 bytes per file (dev corpus
// -107 B, -0.07 %).
#include "tessera/codec/container.h"

#include <cmath>
#include <cstring>

#include <fmt/format.h>

#include "tessera/entropy/bytes.h"

namespace tessera::codec {
namespace {

constexpr char kMagic[4] = {'T', 'E', 'S', 'S'};
constexpr std::size_t kCrcOffset = 6;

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
  w.u32(0);  // CRC, patched below
  w.u8(h.flags);
  w.u8(h.bits);
  w.f32(h.origin.x);
  w.f32(h.origin.y);
  w.f32(h.origin.z);
  w.f32(h.side);
  w.varint(h.num_vertices);
  w.varint(h.num_faces);
  w.u8(static_cast<std::uint8_t>(sections.size()));
  for (std::size_t i = 0; i < sections.size(); ++i) {
    w.u8(sections[i].id);
    if (i + 1 < sections.size()) w.varint(sections[i].bytes.size());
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
  std::uint8_t m, nsec = 0, bits;
  std::uint32_t crc;
  auto& h = pc.header;
  (void)r.u8(m), (void)r.u8(m), (void)r.u8(m), (void)r.u8(m);
  (void)r.u8(h.version);
  (void)r.u8(h.codec);
  (void)r.u32(crc);
  (void)r.u8(h.flags);
  (void)r.u8(bits);
  (void)r.f32(h.origin.x);
  (void)r.f32(h.origin.y);
  (void)r.f32(h.origin.z);
  (void)r.f32(h.side);
  h.bits = bits;
  if (h.version != kFormatVersion)
    return make_error(ErrorCode::kUnsupported, fmt::format("header byte 4: format version {} (this build reads {})",
                                                           h.version, kFormatVersion));
  if (h.codec < 1 || h.codec > kMaxCodecId)
    return make_error(ErrorCode::kUnsupported, fmt::format("header byte 5: unknown codec id {}", h.codec));
  if (h.flags != 0) return make_error(ErrorCode::kUnsupported, fmt::format("header byte 10: unknown flags {:#x}", h.flags));
  if (bits < 1 || bits > 24) return make_error(ErrorCode::kCorrupt, fmt::format("header byte 11: bits {} not in 1..24", bits));
  if (!is_finite(h.origin) || !std::isfinite(h.side) || h.side < 0)
    return make_error(ErrorCode::kCorrupt, "header byte 12: origin/side not finite");
  for (std::uint32_t* count : {&h.num_vertices, &h.num_faces}) {
    std::uint64_t v = 0;
    if (!r.varint(v)) {
      if (r.remaining() >= 10) return make_error(ErrorCode::kCorrupt, "header: bad vertex or face count");
      return make_error(ErrorCode::kTruncated, "header: the vertex and face counts are cut off");
    }
    if (v > 0xFFFFFFFFu)
      return make_error(ErrorCode::kCorrupt, fmt::format("header: count {} does not fit in 32 bits", v));
    *count = static_cast<std::uint32_t>(v);
  }
  if (!r.u8(nsec)) return make_error(ErrorCode::kTruncated, "header: the section count is cut off");
  if (nsec > kMaxSections) return make_error(ErrorCode::kCorrupt, fmt::format("header: {} sections", nsec));
  std::uint64_t total = 0;  // bytes of the sections before the current one
  std::vector<std::uint64_t> sizes;
  std::vector<std::uint8_t> ids;
  for (std::uint8_t i = 0; i < nsec; ++i) {
    std::uint8_t id = 0;
    if (!r.u8(id))
      return make_error(ErrorCode::kTruncated, fmt::format("section table: entry {} of {} cut off", i, nsec));
    for (const std::uint8_t x : ids)
      if (x == id) return make_error(ErrorCode::kCorrupt, fmt::format("section table entry {}: duplicate id {}", i, id));
    ids.push_back(id);
    if (i + 1 == nsec) break;
    std::uint64_t size = 0;
    if (!r.varint(size)) {
      if (r.remaining() >= 10)  // a LEB128 of 10+ bytes the reader refused: not a size
        return make_error(ErrorCode::kCorrupt, fmt::format("section table entry {}: bad size", i));
      return make_error(ErrorCode::kTruncated, fmt::format("section table: entry {} of {} cut off", i, nsec));
    }
    if (size > bytes.size() || total + size > bytes.size())
      return make_error(ErrorCode::kTruncated, fmt::format("section {} (id {}): {} bytes, the file has {}", i, id, size,
                                                           bytes.size()));
    sizes.push_back(size);
    total += size;
  }
  const std::size_t table_end = r.offset();
  if (total > bytes.size() - table_end)
    return make_error(ErrorCode::kTruncated, fmt::format("sections: need {} bytes after the table, file has {}", total,
                                                         bytes.size() - table_end));
  std::size_t at = table_end;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    const std::size_t size = i < sizes.size() ? static_cast<std::size_t>(sizes[i]) : bytes.size() - at;
    pc.sections.push_back({ids[i], bytes.subspan(at, size)});
    at += size;
  }
  total = at;
  if (total != bytes.size())
    return make_error(ErrorCode::kCorrupt, fmt::format("{} trailing bytes after the last section", bytes.size() - total));
  if (verify_checksum) {
    const std::uint32_t actual = file_crc(bytes);
    if (actual != crc)
      return make_error(ErrorCode::kCorrupt,
                        fmt::format("header byte 6: CRC-32 mismatch (stored {:08x}, computed {:08x}): the file is corrupted or "
                                    "truncated", crc, actual));
  }
  pc.header_bytes = table_end;
  return pc;
}

}  // namespace tessera::codec
