// encode_mesh / decode_mesh: quantization (quantization.cpp), Edgebreaker connectivity with interleaved
// predictive geometry (edgebreaker/), wrapped in the .tess container (container.cpp). See docs/format.md.
#include "tessera/codec/codec.h"

#include <algorithm>
#include <thread>

#include <fmt/format.h>

#include "tessera/codec/container.h"
#include "tessera/codec/direct/direct_codec.h"
#include "tessera/codec/edgebreaker/edgebreaker.h"
#include "tessera/codec/fast/fast.h"
#include "tessera/codec/progressive/progressive.h"
#include "tessera/codec/quantization.h"
#include "tessera/codec/surgery/surgery.h"
#include "tessera/codec/guided/guided.h"
#include "tessera/core/topology.h"

namespace tessera {

namespace {
constexpr CodecInfo kCodecs[] = {
    {CodecId::kEdgebreaker, "edgebreaker", "Edgebreaker CLERS with context-coded symbols (default)"},
    {CodecId::kFast, "fast", "Edgebreaker + multi-parallelogram on rANS: ~6x the default's decoding speed, ~10 % larger"},
    {CodecId::kStrips, "strips", "generalized triangle strips with a vertex cache"},
    {CodecId::kGtm, "gtm", "Deering's generalized triangle mesh, 16-entry mesh buffer"},
    {CodecId::kShelling, "shelling", "De Floriani-Magillo-Puppo shelling order, 2-bit SKIP/VERTEX/LEFT/RIGHT codes"},
    {CodecId::kSurgery, "surgery", "Taubin-Rossignac topological surgery, vertex-tree predicted geometry"},
    {CodecId::kGuided, "guided", "geometry-guided connectivity: ball-pivoting rank of the third vertex (seed 001)"},
    {CodecId::kProgressive, "progressive",
     "progressive stream: base mesh + batches of vertex splits, every batch prefix decodes (docs/progressive.md)"},
};
}  // namespace

std::span<const CodecInfo> available_codecs() { return kCodecs; }

const CodecInfo* find_codec(std::string_view name) {
  for (const auto& c : kCodecs)
    if (name == c.name) return &c;
  return nullptr;
}

const char* codec_name(CodecId id) {
  for (const auto& c : kCodecs)
    if (c.id == id) return c.name;
  return "unknown";
}

namespace {

unsigned encode_threads(const EncodeOptions& options) {
  return options.threads ? options.threads : std::max(1u, std::thread::hardware_concurrency());
}

// Writes the .tess container around a codec's sections and fills the statistics every codec reports. The last
// section is the geometry; the ones before it count as connectivity.
std::string package(const Mesh& mesh, const codec::Quantizer& quant, std::uint8_t codec_id,
                    std::span<const codec::SectionInput> sections, std::vector<std::uint32_t>&& final_to_input,
                    EncodeStats* stats) {
  codec::ContainerHeader h;
  h.codec = codec_id;
  h.num_vertices = static_cast<std::uint32_t>(mesh.num_vertices());
  h.num_faces = static_cast<std::uint32_t>(mesh.num_faces());
  h.bits = static_cast<std::uint8_t>(quant.bits);
  h.origin = quant.origin;
  h.side = quant.side;
  std::string out = codec::write_container(h, sections);
  if (stats) {
    stats->vertices = mesh.num_vertices();
    stats->faces = mesh.num_faces();
    stats->bits = quant.bits;
    stats->bytes = out.size();
    std::size_t payload = 0;
    for (const auto& s : sections) payload += s.bytes.size();
    stats->header_bytes = out.size() - payload;
    stats->connectivity_bits = 0;
    for (std::size_t k = 0; k + 1 < sections.size(); ++k) stats->connectivity_bits += 8 * sections[k].bytes.size();
    stats->geometry_bits = sections.empty() ? 0 : 8 * sections.back().bytes.size();
    stats->max_error = quant.max_error(mesh.positions());
    stats->decoded_to_input = std::move(final_to_input);
  }
  return out;
}

}  // namespace

Result<std::string> encode_mesh(const Mesh& mesh, const EncodeOptions& options, EncodeStats* stats) {
  TESSERA_TRY(mesh.validate());
  if (!mesh.all_triangles())
    return make_error(ErrorCode::kUnsupported, "the codec encodes triangle meshes only (triangulate first)");
  if (mesh.num_vertices() >= 0xFFFFFFF0u || mesh.num_faces() >= 0x3FFFFFFFu)
    return make_error(ErrorCode::kLimit, "mesh too large for the .tess format");
  auto resolved = codec::resolve_bits(mesh.positions(), options.bits, options.max_error);
  if (!resolved.ok()) return resolved.take_error();
  const int bits = *resolved;
  const codec::Quantizer quant = codec::Quantizer::fit(mesh.positions(), bits);
  const double nv = mesh.num_vertices() ? static_cast<double>(mesh.num_vertices()) : 1.0;
  switch (options.codec) {
    case CodecId::kStrips:
    case CodecId::kGtm:
    case CodecId::kShelling: {
      const auto method = options.codec == CodecId::kGtm        ? codec::direct::Method::kGtm
                          : options.codec == CodecId::kShelling ? codec::direct::Method::kShelling
                                                                : codec::direct::Method::kStrips;
      auto ds = codec::direct::encode(mesh, quant, method);
      if (!ds.ok()) return ds.take_error();
      const codec::SectionInput sections[] = {{codec::kSectionConnectivity, ds->connectivity},
                                              {codec::kSectionGeometry, ds->geometry}};
      std::string out = package(mesh, quant, static_cast<std::uint8_t>(options.codec), sections,
                                std::move(ds->final_to_input), stats);
      if (stats) stats->extra = std::move(ds->extra);
      return out;
    }
    case CodecId::kSurgery: {
      auto ss = codec::surgery::encode(mesh, quant, stats != nullptr);
      if (!ss.ok()) return ss.take_error();
      const codec::SectionInput sections[] = {{codec::kSectionConnectivity, ss->connectivity},
                                              {codec::kSectionGeometry, ss->geometry}};
      std::string out = package(mesh, quant, codec::kCodecSurgery, sections, std::move(ss->final_to_input), stats);
      if (stats) {
        stats->extra = {{"vst_bits_per_vertex", static_cast<double>(ss->vst_bits) / nv},
                        {"jump_bits_per_vertex", static_cast<double>(ss->jump_bits) / nv},
                        {"triangle_tree_bits_per_vertex", static_cast<double>(ss->tree_bits) / nv},
                        {"marching_bits_per_vertex", static_cast<double>(ss->marching_bits) / nv},
                        {"meta_bits_per_vertex", static_cast<double>(ss->meta_bits) / nv},
                        {"parallelogram_geometry_bits_per_vertex", static_cast<double>(ss->parallelogram_bits) / nv},
                        {"parallelogram_comparison_seconds", ss->parallelogram_seconds},
                        {"predictor_order", static_cast<double>(ss->predictor_order)},
                        {"pieces", static_cast<double>(ss->components)},
                        {"jump_edges", static_cast<double>(ss->jump_edges)},
                        {"vst_runs", static_cast<double>(ss->vst_runs)},
                        {"triangle_runs", static_cast<double>(ss->triangle_runs)}};
      }
      return out;
    }
    case CodecId::kProgressive: {
      ProgressiveOptions po;
      po.bits = bits;
      return progressive_encode(mesh, po, stats);
    }
    case CodecId::kGuided: {
      codec::guided::Options gopt;
      gopt.positions_first = options.guided_positions_first;
      auto gs = codec::guided::encode(mesh, quant, gopt);
      if (!gs.ok()) return gs.take_error();
      const codec::SectionInput sections[] = {{codec::kSectionConnectivity, gs->connectivity},
                                              {codec::kSectionGeometry, gs->geometry}};
      std::string out = package(mesh, quant, codec::kCodecGuided, sections, std::move(gs->final_to_input), stats);
      if (stats) {
        const double ncodes = static_cast<double>(gs->codes);
        auto topo = analyze_topology(mesh);
        stats->extra.emplace_back("positions_first", options.guided_positions_first ? 1.0 : 0.0);
        stats->extra.emplace_back("codes", ncodes);
        stats->extra.emplace_back("share_of_code_0",
                                  gs->codes ? static_cast<double>(gs->code_histogram[0]) / ncodes : 0.0);
        stats->extra.emplace_back("E_G", codec::guided::entropy_bits(gs->code_histogram) * ncodes / nv);
        stats->extra.emplace_back("E_V", topo.ok() ? topo->valence_entropy : 0.0);
        stats->extra.emplace_back("connectivity_bits_per_vertex", static_cast<double>(stats->connectivity_bits) / nv);
      }
      return out;
    }
    case CodecId::kFast: {
      auto encoded = codec::fast::encode(mesh, quant);
      if (!encoded.ok()) return encoded.take_error();
      const codec::SectionInput sections[] = {{codec::kSectionConnectivity, encoded->connectivity},
                                              {codec::kSectionGeometry, encoded->geometry}};
      return package(mesh, quant, codec::kCodecFast, sections, std::move(encoded->final_to_input), stats);
    }
    case CodecId::kEdgebreaker: {
      auto encoded = codec::eb::encode(mesh, quant, encode_threads(options));
      if (!encoded.ok()) return encoded.take_error();
      codec::eb::EncodedStreams& streams = *encoded;
      const codec::SectionInput sections[] = {{codec::kSectionConnectivity, streams.connectivity},
                                              {codec::kSectionGeometry, streams.geometry}};
      return package(mesh, quant, codec::kCodecEdgebreaker, sections, std::move(streams.final_to_input), stats);
    }
  }
  return make_error(ErrorCode::kUnsupported,
                    fmt::format("codec id {} is not available in this build", static_cast<int>(options.codec)));
}

namespace {

codec::Quantizer quantizer_of(const codec::ContainerHeader& h) {
  codec::Quantizer q;
  q.origin = h.origin;
  q.side = h.side;
  q.bits = h.bits;
  return q;
}

// The connectivity and geometry sections (every codec but the progressive one).
struct TwoSections {
  std::span<const std::uint8_t> connectivity, geometry;
};
Result<TwoSections> two_sections(const codec::ParsedContainer& pc) {
  const auto* c = pc.find(codec::kSectionConnectivity);
  const auto* g = pc.find(codec::kSectionGeometry);
  if (!c || !g || pc.sections.size() != 2)
    return make_error(ErrorCode::kCorrupt, "section table: need exactly the connectivity and geometry sections");
  return TwoSections{c->bytes, g->bytes};
}

Result<Mesh> decode_two_section(const codec::ParsedContainer& pc, unsigned threads, codec::fast::Decoder* fast) {
  auto s = two_sections(pc);
  if (!s.ok()) return s.take_error();
  const codec::Quantizer q = quantizer_of(pc.header);
  const auto nv = pc.header.num_vertices, nf = pc.header.num_faces;
  switch (pc.header.codec) {
    case codec::kCodecSurgery: return codec::surgery::decode(s->connectivity, s->geometry, q, nv, nf);
    case codec::kCodecFast:
      return fast ? fast->decode(s->connectivity, s->geometry, q, {nv, nf}, threads)
                  : codec::fast::decode(s->connectivity, s->geometry, q, {nv, nf}, threads);
    case codec::kCodecGuided: return codec::guided::decode(s->connectivity, s->geometry, q, nv, nf);
    default: {
      const auto method = pc.header.codec == codec::kCodecGtm        ? codec::direct::Method::kGtm
                          : pc.header.codec == codec::kCodecShelling ? codec::direct::Method::kShelling
                                                                     : codec::direct::Method::kStrips;
      return codec::direct::decode(s->connectivity, s->geometry, q, nv, nf, method);
    }
  }
}

Result<Mesh> decode_edgebreaker(const codec::ParsedContainer& pc) {
  auto s = two_sections(pc);
  if (!s.ok()) return s.take_error();
  const codec::Quantizer quant = quantizer_of(pc.header);
  codec::eb::DecodeLimits limits;
  limits.num_vertices = pc.header.num_vertices;
  limits.num_faces = pc.header.num_faces;
  return codec::eb::decode(s->connectivity, s->geometry, quant, limits);
}

Result<Mesh> decode_any(std::span<const std::uint8_t> bytes, const DecodeOptions& options, codec::fast::Decoder* fast) {
  // The progressive stream has its own layout after the common magic, version and codec bytes (per-LOD CRCs,
  // so that a prefix stays decodable); decode_mesh wants the whole mesh, so a stream cut inside a later LOD is
  // kTruncated here (progressive_decode gives the LOD).
  if (bytes.size() > 5 && bytes[0] == 'T' && bytes[1] == 'E' && bytes[2] == 'S' && bytes[3] == 'S' &&
      bytes[5] == codec::kCodecProgressive) {
    ProgressiveDecodeInfo info;
    auto m = progressive_decode(bytes, -1, &info, options.verify_checksum);
    if (m.ok() && info.truncated)
      return make_error(ErrorCode::kTruncated, fmt::format("progressive stream ends inside LOD {} of {} ({} bytes)",
                                                           info.lod + 1, info.lods, bytes.size()));
    return m;
  }
  auto pc = codec::parse_container(bytes, options.verify_checksum);
  if (!pc.ok()) return pc.take_error();
  switch (pc->header.codec) {
    case codec::kCodecEdgebreaker: return decode_edgebreaker(*pc);
    case codec::kCodecStrips:
    case codec::kCodecGtm:
    case codec::kCodecShelling:
    case codec::kCodecSurgery:
    case codec::kCodecGuided:
    case codec::kCodecFast: return decode_two_section(*pc, options.threads, fast);
    default:
      return make_error(ErrorCode::kUnsupported,
                        fmt::format("header byte 5: codec id {} is not decoded by this build", pc->header.codec));
  }
}

}  // namespace

Result<Mesh> decode_mesh(std::span<const std::uint8_t> bytes, const DecodeOptions& options) {
  return decode_any(bytes, options, nullptr);
}

MeshDecoder::MeshDecoder() = default;
MeshDecoder::~MeshDecoder() = default;
Result<Mesh> MeshDecoder::decode(std::span<const std::uint8_t> bytes, const DecodeOptions& options) {
  if (!fast_) fast_ = std::make_unique<codec::fast::Decoder>();
  return decode_any(bytes, options, fast_.get());
}

}  // namespace tessera
