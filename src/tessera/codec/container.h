// The .tess container: a 28-byte fixed header, the vertex and face counts as LEB128 varints, a section table (a
// u8 count; per section a u8 id and, but for the last, a LEB128 size) and the section payloads (docs/format.md).
//
// Contract: write_container lays out the header and sections and fills in the CRC-32. parse_container checks
// magic, version, reserved fields, the section table against the real byte count (no size is trusted), and the
// CRC-32 (unless verify_checksum is false, which the fuzz tests use to reach the section decoders); failures
// are kParse (not a .tess file), kUnsupported (newer version / unknown codec or flags), kTruncated, kCorrupt.
// Sections returned are views into the input buffer. O(size).
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "tessera/core/result.h"
#include "tessera/core/vec.h"

namespace tessera::codec {

constexpr std::uint8_t kFormatVersion = 6;  // 6: compact header, no meta section; 5: angle prediction flag in the geometry header; 4: progressive header v2, codec 8; 3: compact section table; 2: trained model priors; older is rejected
constexpr std::uint8_t kCodecEdgebreaker = 1;
constexpr std::uint8_t kCodecStrips = 2;  // codec/direct: strip_coder connectivity
constexpr std::uint8_t kCodecGtm = 3;     // codec/direct: Deering generalized triangle mesh
constexpr std::uint8_t kCodecShelling = 4;
constexpr std::uint8_t kCodecSurgery = 5;
constexpr std::uint8_t kCodecGuided = 6;
constexpr std::uint8_t kCodecProgressive = 7;
constexpr std::uint8_t kCodecFast = 8;  // codec/fast: rANS Edgebreaker + multi-parallelogram, for decode speed
constexpr std::uint8_t kMaxCodecId = 8;  // ids the container accepts; decode_mesh says which this build decodes
constexpr std::size_t kFixedHeaderBytes = 28;  // then varint V, varint F, u8 section count, the table
constexpr std::uint8_t kMaxSections = 16;

// Id 1 was the Edgebreaker codec's empty meta section (format version 5 and before); no codec writes it now.
enum SectionId : std::uint8_t { kSectionMeta = 1, kSectionConnectivity = 2, kSectionGeometry = 3 };

struct ContainerHeader {
  std::uint8_t version = kFormatVersion;
  std::uint8_t codec = kCodecEdgebreaker;
  std::uint8_t flags = 0;
  std::uint32_t num_vertices = 0;
  std::uint32_t num_faces = 0;
  std::uint8_t bits = 12;
  Vec3f origin{0, 0, 0};
  float side = 0;
};

struct SectionView {
  std::uint8_t id = 0;
  std::span<const std::uint8_t> bytes;
};

struct ParsedContainer {
  ContainerHeader header;
  std::vector<SectionView> sections;
  std::size_t header_bytes = 0;  // fixed header + section table
  const SectionView* find(std::uint8_t id) const {
    for (const auto& s : sections)
      if (s.id == id) return &s;
    return nullptr;
  }
};

struct SectionInput {
  std::uint8_t id;
  std::string_view bytes;
};

std::string write_container(const ContainerHeader& header, std::span<const SectionInput> sections);
Result<ParsedContainer> parse_container(std::span<const std::uint8_t> bytes, bool verify_checksum = true);

}  // namespace tessera::codec
