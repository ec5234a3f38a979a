// Progressive decoder: header and LOD table, the base mesh (Edgebreaker sections), then each batch of vertex
// splits (Hoppe 1996's vsplit, grouped and coded as in Pajarola & Rossignac 2000 "Compressed progressive
// meshes": a split bit per vertex, the two cut edges as positions in the vertex's ring, the new vertex's
// position predicted from its ring). The batch decoder is the exact mirror of encode_batch in
// progressive_encoder.cpp; both run Topo / ring_of / split from progressive_common.h. Positions of LOD k are on
// the grid of the table's precision p_k (cell centres of the Q grid); a batch whose precision rises opens with a
// refinement record for every vertex decoded before it.
//
// Safety: the LOD table (stream length T, per LOD precision and Hausdorff code) is validated as a whole; each LOD
// record's size and counts (at its start, walk_lods) before anything is allocated for it: inside T, vertex
// growth per batch at most the previous count and at most what the record's bytes can justify (a range-coded
// binary decision costs >= ~1/640 bit, a split needs >= 11 decisions), faces growing by exactly two per split,
// the last record ending exactly at T. Every decoded split is checked against the ring it refers to, every
// coordinate against the grid; a decoded batch must announce exactly the table's counts. A split can only
// produce a valid mesh (it is applied to a clean vertex only), so any accepted stream is a valid mesh.
#include <algorithm>
#include <cstring>

#include <fmt/format.h>

#include "tessera/codec/container.h"
#include "tessera/codec/edgebreaker/edgebreaker.h"
#include "tessera/codec/progressive/progressive.h"
#include "tessera/codec/progressive/progressive_common.h"
#include "tessera/codec/progressive/removal.h"
#include "tessera/entropy/bytes.h"

namespace tessera {

using codec::prog::Topo;
using codec::prog::Ring;

namespace codec::prog {

namespace {
constexpr char kMagic[4] = {'T', 'E', 'S', 'S'};
std::uint64_t justified(std::size_t bytes) { return (static_cast<std::uint64_t>(bytes) + 8) * 9400; }

bool read_varint(std::span<const std::uint8_t> b, std::size_t& pos, std::uint64_t& v) {
  v = 0;
  for (int shift = 0; shift < 64; shift += 7) {
    if (pos >= b.size()) return false;
    const std::uint8_t c = b[pos++];
    v |= static_cast<std::uint64_t>(c & 0x7F) << shift;
    if (!(c & 0x80)) return true;
  }
  return false;
}
}  // namespace

std::uint16_t header_crc(std::span<const std::uint8_t> b, std::size_t header_end) {
  std::vector<std::uint8_t> covered(b.begin(), b.begin() + static_cast<std::ptrdiff_t>(kHeaderCrcAt));
  covered.insert(covered.end(), b.begin() + static_cast<std::ptrdiff_t>(kFixedHeader),
                 b.begin() + static_cast<std::ptrdiff_t>(header_end));
  return entropy::crc16_ccitt(covered.data(), covered.size());
}

// Parses the fixed header and the LOD table. kTruncated when `bytes` ends inside them.
Result<ProgressiveHeader> parse_header(std::span<const std::uint8_t> bytes, bool verify_checksum) {
  if (std::memcmp(bytes.data(), kMagic, std::min<std::size_t>(4, bytes.size())) != 0)
    return make_error(ErrorCode::kParse, "not a .tess file (bad magic)");
  if (bytes.size() < kFixedHeader)
    return make_error(ErrorCode::kTruncated,
                      fmt::format("progressive header: {} bytes, need {}", bytes.size(), kFixedHeader));
  entropy::ByteReader r(bytes);
  std::uint8_t m = 0, version = 0, codec = 0, flags = 0, method = 0, bits = 0;
  std::uint16_t crc = 0;
  ProgressiveHeader h;
  float diag = 0;
  (void)r.u8(m), (void)r.u8(m), (void)r.u8(m), (void)r.u8(m);
  (void)r.u8(version);
  (void)r.u8(codec);
  (void)r.u8(flags);
  (void)r.u8(method);
  (void)r.u8(bits);
  (void)r.f32(h.origin.x);
  (void)r.f32(h.origin.y);
  (void)r.f32(h.origin.z);
  (void)r.f32(h.side);
  (void)r.f32(diag);
  (void)r.u16(crc);
  if (version != codec::kFormatVersion)
    return make_error(ErrorCode::kUnsupported,
                      fmt::format("header byte 4: format version {} (this build reads {})", version, codec::kFormatVersion));
  if (codec != 7) return make_error(ErrorCode::kCorrupt, fmt::format("header byte 5: codec {} is not progressive", codec));
  if ((flags & ~1u) != 0)
    return make_error(ErrorCode::kUnsupported, fmt::format("header byte 6: unknown flags {:#x}", flags));
  h.snap = (flags & 1u) != 0;
  if (method > 1) return make_error(ErrorCode::kCorrupt, fmt::format("header byte 7: unknown method {}", method));
  h.method = static_cast<ProgressiveMethod>(method);
  if (bits < 1 || bits > 24) return make_error(ErrorCode::kCorrupt, fmt::format("header byte 8: bits {} not in 1..24", bits));
  if (!is_finite(h.origin) || !std::isfinite(h.side) || h.side < 0 || !std::isfinite(diag) || diag < 0)
    return make_error(ErrorCode::kCorrupt, "header byte 9: origin/side/diagonal not finite");
  h.bits = bits;
  h.diagonal = diag;
  // Then varints: vertices, faces, LODs, stream length (kTruncated while incomplete); the table (variable
  // length); then the CRC and the LOD records the bytes hold (walk_lods).
  std::size_t pos = kFixedHeader;
  auto truncated = [&](const char* what) {
    return make_error(ErrorCode::kTruncated, fmt::format("LOD table: ends inside {}", what));
  };
  auto field = [&](const char* what, std::uint64_t max, std::uint64_t& v) -> Status {
    const std::size_t start = pos;
    if (!read_varint(bytes, pos, v)) {
      if (pos >= bytes.size() && bytes.size() - start < 10) return truncated(what);
      return make_error(ErrorCode::kCorrupt, fmt::format("header byte {}: bad varint ({})", start, what));
    }
    if (v > max) return make_error(ErrorCode::kCorrupt, fmt::format("header byte {}: {} {} above {}", start, what, v, max));
    return {};
  };
  std::uint64_t nv = 0, nf = 0, nlods = 0, total = 0;
  TESSERA_TRY(field("the vertex count", 0xFFFFFFFFu, nv));
  TESSERA_TRY(field("the face count", 0xFFFFFFFFu, nf));
  TESSERA_TRY(field("the LOD count", kMaxLods, nlods));
  if (nlods < 1) return make_error(ErrorCode::kCorrupt, fmt::format("header: {} LODs (1..{} allowed)", nlods, kMaxLods));
  TESSERA_TRY(field("the stream length", 0xFFFFFFFEu, total));
  h.num_vertices = static_cast<std::uint32_t>(nv);
  h.num_faces = static_cast<std::uint32_t>(nf);
  h.stream_bytes = total;
  h.lods.resize(nlods);
  // LOD 0: u8 precision, varint Hausdorff code; for L >= 3 the bit-packed rest (append_lod_table_bits): the
  // Exp-Golomb order, per LOD 0 < k < L-1 the zigzag fall of the code and the precision rise; the last LOD: code 0,
  // precision = bits.
  if (pos >= bytes.size()) return truncated("LOD 0's entry");
  {
    const int lod_bits = bytes[pos++];
    if (lod_bits < 1 || lod_bits > bits)
      return make_error(ErrorCode::kCorrupt,
                        fmt::format("LOD table byte {}: LOD 0 precision {} not in 1..{}", pos - 1, lod_bits, bits));
    const std::size_t code_at = pos;
    std::uint64_t code = 0;
    if (!read_varint(bytes, pos, code)) {
      if (pos >= bytes.size() && bytes.size() - code_at < 10) return truncated("LOD 0's entry");
      return make_error(ErrorCode::kCorrupt, fmt::format("LOD table byte {}: bad varint", code_at));
    }
    if (code > kHausdorffMaxCode)
      return make_error(ErrorCode::kCorrupt,
                        fmt::format("LOD table byte {}: Hausdorff code {} not in 0..{}", code_at, code, kHausdorffMaxCode));
    h.lods[0].bits = lod_bits;
    h.lods[0].hausdorff = hausdorff_from_code(static_cast<std::uint16_t>(code), diag);
    if (nlods == 1 && (code != 0 || lod_bits != bits))
      return make_error(ErrorCode::kCorrupt, "LOD table: a single LOD must have code 0 and the stream's precision");
    std::int64_t prev_code = static_cast<std::int64_t>(code);
    // Bit reader over the bytes after LOD 0's entry; kTruncated when they end inside the table.
    const std::size_t bits_at = pos;
    std::size_t bit = 0;  // bits consumed from bits_at
    bool out_of_bytes = false;
    auto get = [&](int n) -> std::uint64_t {
      std::uint64_t v = 0;
      for (int i = 0; i < n; ++i) {
        const std::size_t at = bits_at + bit / 8;
        if (at >= bytes.size()) {
          out_of_bytes = true;
          return 0;
        }
        v = (v << 1) | ((bytes[at] >> (7 - bit % 8)) & 1u);
        ++bit;
      }
      return v;
    };
    // Exp-Golomb of order g; false when the prefix is longer than any valid table's.
    auto get_eg = [&](int g, std::uint64_t& v) {
      int zeros = 0;
      while (get(1) == 0) {
        if (out_of_bytes) return true;
        if (++zeros > kLodTableMaxZeros) return false;
      }
      if (out_of_bytes) return true;
      const std::uint64_t x = (std::uint64_t{1} << (zeros + g)) | get(zeros + g);
      v = x - (std::uint64_t{1} << g);
      return true;
    };
    if (nlods >= 3) {
      const int g = static_cast<int>(get(2));
      for (std::size_t i = 1; i + 1 < nlods; ++i) {
        std::uint64_t fall = 0, rise = 0;
        const std::size_t entry_at = bits_at + bit / 8;
        if (!get_eg(g, fall) || !get_eg(0, rise))
          return make_error(ErrorCode::kCorrupt, fmt::format("LOD table byte {}: bad Exp-Golomb code", entry_at));
        if (out_of_bytes) return truncated("an entry");
        if (fall > 2 * static_cast<std::uint64_t>(kHausdorffMaxCode))
          return make_error(ErrorCode::kCorrupt, fmt::format("LOD table byte {}: Hausdorff step {} too large", entry_at, fall));
        const auto f = static_cast<std::int64_t>(fall / 2);
        const std::int64_t c = prev_code - ((fall & 1u) ? -(f + 1) : f);
        if (c < 0 || c > kHausdorffMaxCode)
          return make_error(ErrorCode::kCorrupt, fmt::format("LOD table byte {}: Hausdorff code {} not in 0..{}", entry_at,
                                                             c, kHausdorffMaxCode));
        const int lod_bits_k = h.lods[i - 1].bits + static_cast<int>(std::min<std::uint64_t>(rise, 64));
        if (lod_bits_k > bits)
          return make_error(ErrorCode::kCorrupt, fmt::format("LOD table byte {}: LOD {} precision {} + {} above {}",
                                                             entry_at, i, h.lods[i - 1].bits, rise, bits));
        h.lods[i].bits = lod_bits_k;
        h.lods[i].hausdorff = hausdorff_from_code(static_cast<std::uint16_t>(c), diag);
        if (!std::isfinite(h.lods[i].hausdorff))
          return make_error(ErrorCode::kCorrupt, fmt::format("LOD table byte {}: Hausdorff code {} overflows", entry_at, c));
        prev_code = c;
      }
      // Zero padding to the byte.
      while (bit % 8 != 0) {
        if (get(1) != 0) return make_error(ErrorCode::kCorrupt, "LOD table: padding bits not zero");
        if (out_of_bytes) return truncated("the table's padding");
      }
      pos = bits_at + bit / 8;
    }
    if (nlods >= 2) {
      h.lods[nlods - 1].bits = bits;  // the last LOD: code 0 (distance 0), the stream's precision
      h.lods[nlods - 1].hausdorff = 0;
    }
  }
  const std::size_t header_end = pos;
  if (verify_checksum && header_crc(bytes, header_end) != crc)
    return make_error(ErrorCode::kCorrupt, "header byte 29: CRC-16 of the header and LOD table does not match");
  h.header_bytes = header_end;
  if (h.stream_bytes < header_end)
    return make_error(ErrorCode::kCorrupt, fmt::format("LOD table: stream length {} inside the header", h.stream_bytes));
  if (h.lods.back().bits != h.bits)
    return make_error(ErrorCode::kCorrupt, fmt::format("LOD table: the last LOD's precision {} is not the stream's {}",
                                                       h.lods.back().bits, h.bits));
  for (LodInfo& l : h.lods) l.begin_offset = l.end_offset = h.stream_bytes;
  TESSERA_TRY(walk_lods(bytes, h));
  return h;
}

Status check_lod(std::span<const std::uint8_t> bytes, const LodInfo& l, int index) {
  // Record: varint size, checksum of the rest, counts (read by walk_lods), payload.
  std::size_t sp = static_cast<std::size_t>(l.begin_offset);
  std::uint64_t size = 0;
  if (l.end_offset > bytes.size() || !read_varint(bytes, sp, size) || sp + size != l.end_offset)
    return make_error(ErrorCode::kInternal, "progressive: LOD record lost");
  const std::size_t cb = lod_crc_bytes(size);
  std::uint32_t crc = 0;
  for (std::size_t k = 0; k < cb; ++k) crc |= static_cast<std::uint32_t>(bytes[sp + k]) << (8 * k);
  const auto checked = bytes.subspan(sp + cb, static_cast<std::size_t>(l.end_offset) - sp - cb);
  if (lod_checksum(checked.data(), checked.size(), cb) != crc)
    return make_error(ErrorCode::kCorrupt, fmt::format("LOD {} (bytes {}..{}): CRC-{} mismatch", index, l.begin_offset,
                                                       l.end_offset, 8 * cb));
  return {};
}

Status walk_lods(std::span<const std::uint8_t> bytes, ProgressiveHeader& h) {
  const auto nlods = h.lods.size();
  std::uint64_t pos = h.known_lods == 0 ? h.header_bytes : h.lods[h.known_lods - 1].end_offset;
  while (h.known_lods < nlods) {
    const std::size_t i = h.known_lods;
    const std::uint64_t at = pos;
    if (at >= h.stream_bytes)
      return make_error(ErrorCode::kCorrupt, fmt::format("LOD {} would start at byte {}, the stream ends at {}", i, at,
                                                         h.stream_bytes));
    if (at >= bytes.size()) return {};
    std::size_t p = static_cast<std::size_t>(at);
    std::uint64_t size = 0;
    if (!read_varint(bytes, p, size)) {
      if (p >= bytes.size() && bytes.size() - at < 10 && bytes.size() < h.stream_bytes) return {};  // more bytes needed
      return make_error(ErrorCode::kCorrupt, fmt::format("LOD {} byte {}: bad varint", i, at));
    }
    const std::uint64_t end = p + size;
    if (size > h.stream_bytes || end > h.stream_bytes)
      return make_error(ErrorCode::kCorrupt, fmt::format("LOD {} byte {}: {} bytes run past the stream's end ({})", i, at,
                                                         size, h.stream_bytes));
    const std::size_t cb = lod_crc_bytes(size);
    if (size < cb + 1)
      return make_error(ErrorCode::kCorrupt, fmt::format("LOD {} byte {}: {} bytes", i, at, size));
    // The counts follow the checksum.
    std::size_t q = p + cb;
    std::uint64_t counts[2] = {0, 0};
    for (int fi = 0; fi < (i == 0 ? 2 : 1); ++fi) {
      const std::size_t start = q;
      if (q >= bytes.size() || !read_varint(bytes, q, counts[fi])) {
        if (q >= bytes.size() && bytes.size() < end) return {};  // more bytes needed
        return make_error(ErrorCode::kCorrupt, fmt::format("LOD {} byte {}: bad count", i, start));
      }
      if (q > end || counts[fi] > 0xFFFFFFFFu)
        return make_error(ErrorCode::kCorrupt, fmt::format("LOD {} byte {}: bad count", i, start));
    }
    LodInfo& l = h.lods[i];
    l.begin_offset = at;
    l.end_offset = end;
    l.payload_offset = q;
    if (i == 0) {
      l.vertices = static_cast<std::uint32_t>(counts[0]);
      l.faces = static_cast<std::uint32_t>(counts[1]);
    } else {
      const LodInfo& pl = h.lods[i - 1];
      const std::uint64_t dv = counts[0];
      if (dv == 0 || dv > pl.vertices || dv > justified(static_cast<std::size_t>(size)) / 11 ||
          pl.faces + 2 * dv > 0xFFFFFFFFu)
        return make_error(ErrorCode::kCorrupt,
                          fmt::format("LOD {} byte {}: adds {} vertices to LOD {} ({} vertices) in {} bytes: impossible",
                                      i, at, dv, i - 1, pl.vertices, size));
      l.vertices = static_cast<std::uint32_t>(pl.vertices + dv);
      l.faces = static_cast<std::uint32_t>(pl.faces + 2 * dv);
    }
    ++h.known_lods;
    pos = end;
  }
  if (pos != h.stream_bytes)
    return make_error(ErrorCode::kCorrupt, fmt::format("the last LOD ends at byte {}, the header says {}", pos,
                                                       h.stream_bytes));
  if (h.lods.back().vertices != h.num_vertices || h.lods.back().faces != h.num_faces)
    return make_error(ErrorCode::kCorrupt, "LOD table: the last LOD's counts differ from the header's");
  return {};
}

Status decode_base(std::span<const std::uint8_t> payload, const Quantizer& quant, std::uint32_t nv, std::uint32_t nf,
                   Topo& out, int bits) {
  const int shift = quant.bits - bits;
  const Quantizer cq = coarse_quantizer(quant, bits);
  std::size_t pos = 0;
  std::uint64_t conn_len = 0;
  if (!read_varint(payload, pos, conn_len) || conn_len > payload.size() - pos)
    return make_error(ErrorCode::kCorrupt, "base mesh: connectivity length exceeds the LOD");
  const auto conn = payload.subspan(pos, conn_len);
  const auto geom = payload.subspan(pos + conn_len);
  eb::DecodeLimits limits;
  limits.num_vertices = nv;
  limits.num_faces = nf;
  auto m = eb::decode(conn, geom, cq, limits);
  if (!m.ok()) {
    Error e = m.take_error();
    if (e.code == ErrorCode::kTruncated) e.code = ErrorCode::kCorrupt;  // the LOD's bytes are all there
    e.message = "base mesh: " + e.message;
    return e;
  }
  if (m->num_vertices() != nv || m->num_faces() != nf || !m->all_triangles())
    return make_error(ErrorCode::kCorrupt, "base mesh: counts differ from the LOD table");
  out = Topo{};
  out.q.resize(nv);
  out.vf.resize(nv);
  for (std::uint32_t v = 0; v < nv; ++v) {
    const Vec3f p = m->position(VertexId(v));
    for (int c = 0; c < 3; ++c) out.q[v][c] = cell_centre(static_cast<std::int32_t>(cq.quantize(p[c], c)), shift);
  }
  out.tri.reserve(nf);
  for (std::uint32_t f = 0; f < nf; ++f) {
    const auto t = m->triangle(FaceId(f));
    out.add_face(t[0].value, t[1].value, t[2].value);
  }
  return {};
}

Status decode_batch(std::span<const std::uint8_t> payload, const Quantizer& quant, std::uint32_t new_vertices,
                    Models& models, Topo& m, int from, int to) {
  // Written with finish_batch: no lead byte, minimal flush (zeros past the end are part of the stream).
  entropy::RangeDecoder cd(payload.data(), payload.size(), entropy::RangeDecoder::kNoLeadByte);
  if (to < from) decode_refinement(models.refine, cd, m, from, to);
  const auto n = static_cast<std::uint32_t>(m.q.size());
  std::vector<std::uint8_t> excluded(n, 0);
  std::vector<std::uint32_t> chosen;
  chosen.reserve(new_vertices);
  Ring r;
  for (std::uint32_t v = 0; v < n; ++v) {
    if (excluded[v] || !ring_of(m, v, r)) continue;
    std::uint32_t ex = 0;
    for (std::uint32_t i = 0; i < r.k; ++i) ex += excluded[r.v[i]];
    if (!cd.decode(models.sel[split_context(m, v, r, ex)])) continue;
    if (chosen.size() == new_vertices)
      return make_error(ErrorCode::kCorrupt, "batch: more vertex splits than the LOD table announces");
    chosen.push_back(v);
    for (std::uint32_t i = 0; i < r.k; ++i) excluded[r.v[i]] = 1;
  }
  if (chosen.size() != new_vertices)
    return make_error(ErrorCode::kCorrupt, fmt::format("batch: {} vertex splits, the LOD table announces {}",
                                                       chosen.size(), new_vertices));
  m.q.reserve(n + new_vertices);
  m.vf.reserve(n + new_vertices);
  m.tri.reserve(m.tri.size() + 2 * static_cast<std::size_t>(new_vertices));
  const auto max_code = static_cast<std::int32_t>(quant.max_code());
  Ring ru;
  for (const std::uint32_t v : chosen) {
    if (!ring_of(m, v, r)) return make_error(ErrorCode::kInternal, "batch: a chosen vertex lost its clean ring");
    const std::uint32_t delta = models.span[r.k].decode(cd);
    if (delta < 1 || delta >= r.k)
      return make_error(ErrorCode::kCorrupt, fmt::format("batch: split of vertex {} spans {} of its {} faces", v,
                                                         delta, r.k));
    const std::uint32_t z = models.start[std::min<std::uint32_t>(delta, 11)].decode(cd);
    if (z >= r.k)
      return make_error(ErrorCode::kCorrupt, fmt::format("batch: split of vertex {} starts at rank {} of {}",
                                                         v, z, r.k));
    std::uint32_t order[kMaxRing];
    start_order(m, v, r, delta, order);
    const std::uint32_t a = order[z];
    const auto u = static_cast<std::uint32_t>(m.q.size());
    m.q.push_back({0, 0, 0});
    m.vf.emplace_back();
    split(m, v, r, a, delta, u);
    if (!ring_of(m, u, ru)) return make_error(ErrorCode::kInternal, "batch: a split produced an unclean vertex");
    const RingFrame fr = ring_frame(m, ru, v, kSplitVertexExtraWeight);
    const int ctx = residual_context(m, ru, fr, to);
    IVec3 qu;
    std::int64_t bad = 0;
    if (!decode_ring_position(models.res, cd, fr, ctx, max_code, qu, bad, to))
      return make_error(ErrorCode::kCorrupt, fmt::format("batch: vertex {} coordinate {} off the grid", u, bad));
    m.q[u] = qu;
  }
  return {};
}

}  // namespace codec::prog

// --- streaming state ---

struct ProgressiveDecoder::State {
  bool verify = true;
  std::vector<std::uint8_t> buf;
  bool have_header = false;
  ProgressiveHeader header;
  codec::Quantizer quant;
  Topo topo;
  codec::prog::Models models;
  codec::prog::RemovalModels rmodels;
  int done_lods = 0;
  bool failed = false;
  Error error;
  int stop_after = -1;  // decode at most this many LODs (-1: all)

  // Decodes complete LODs from `bytes` (the whole stream received so far).
  Status advance(std::span<const std::uint8_t> bytes) {
    if (failed) return error;
    Status s = advance_impl(bytes);
    if (!s.ok()) {
      failed = true;
      error = s.error();
    }
    return s;
  }

 private:
  Status advance_impl(std::span<const std::uint8_t> bytes) {
    if (!have_header) {
      auto h = codec::prog::parse_header(bytes, verify);
      if (!h.ok()) {
        if (h.error().code == ErrorCode::kTruncated) return {};  // wait for more bytes
        return h.take_error();
      }
      header = std::move(*h);
      have_header = true;
      models.res.snap_on = header.snap;
      rmodels.res.snap_on = header.snap;
      quant.origin = header.origin;
      quant.side = header.side;
      quant.bits = header.bits;
    }
    if (bytes.size() > header.stream_bytes)
      return make_error(ErrorCode::kCorrupt, fmt::format("{} bytes after the last LOD",
                                                         bytes.size() - header.stream_bytes));
    TESSERA_TRY(codec::prog::walk_lods(bytes, header));
    while (done_lods < static_cast<int>(header.known_lods) && (stop_after < 0 || done_lods < stop_after)) {
      const LodInfo& l = header.lods[static_cast<std::size_t>(done_lods)];
      if (bytes.size() < l.end_offset) break;
      if (verify) TESSERA_TRY(codec::prog::check_lod(bytes, l, done_lods));
      const auto rest_at = static_cast<std::size_t>(l.payload_offset);
      const auto payload = bytes.subspan(rest_at, static_cast<std::size_t>(l.end_offset) - rest_at);
      Status s;
      if (done_lods == 0) {
        s = codec::prog::decode_base(payload, quant, l.vertices, l.faces, topo, l.bits);
      } else {
        const LodInfo& p = header.lods[static_cast<std::size_t>(done_lods - 1)];
        const int from = header.bits - p.bits, to = header.bits - l.bits;
        s = header.method == ProgressiveMethod::kRemoval
                ? codec::prog::removal_decode_batch(payload, quant, l.vertices - p.vertices, rmodels, topo, from, to)
                : codec::prog::decode_batch(payload, quant, l.vertices - p.vertices, models, topo, from, to);
      }
      if (!s.ok()) {
        Error e = s.take_error();
        e.message = fmt::format("LOD {} (bytes {}..{}): {}", done_lods, l.begin_offset, l.end_offset, e.message);
        return e;
      }
      if (topo.q.size() != l.vertices || topo.tri.size() != l.faces)
        return make_error(ErrorCode::kInternal, "decoded LOD counts differ from the table");
      ++done_lods;
    }
    return {};
  }
};

ProgressiveDecoder::ProgressiveDecoder(bool verify_checksum) : s_(std::make_unique<State>()) {
  s_->verify = verify_checksum;
}
ProgressiveDecoder::~ProgressiveDecoder() = default;

Status ProgressiveDecoder::feed(std::span<const std::uint8_t> bytes) {
  if (s_->failed) return s_->error;
  s_->buf.insert(s_->buf.end(), bytes.begin(), bytes.end());
  // Nothing new can complete until the next boundary: skip the work (the header is re-parsed only while short).
  if (s_->have_header && s_->done_lods < static_cast<int>(s_->header.known_lods) &&
      s_->buf.size() < s_->header.lods[static_cast<std::size_t>(s_->done_lods)].end_offset)
    return {};
  return s_->advance(s_->buf);
}
bool ProgressiveDecoder::has_header() const { return s_->have_header; }
const ProgressiveHeader& ProgressiveDecoder::header() const { return s_->header; }
int ProgressiveDecoder::complete_lods() const { return s_->done_lods; }
bool ProgressiveDecoder::done() const {
  return s_->have_header && s_->done_lods == static_cast<int>(s_->header.lods.size());
}
Mesh ProgressiveDecoder::mesh() const {
  if (s_->done_lods == 0) return Mesh{};
  return codec::prog::to_mesh(s_->topo, s_->quant);
}
std::size_t ProgressiveDecoder::bytes_received() const { return s_->buf.size(); }

Result<ProgressiveHeader> progressive_lods(std::span<const std::uint8_t> bytes, bool verify_checksum) {
  return codec::prog::parse_header(bytes, verify_checksum);
}

Result<Mesh> progressive_decode(std::span<const std::uint8_t> bytes, int lod, ProgressiveDecodeInfo* info,
                                bool verify_checksum) {
  ProgressiveDecoder::State st;
  st.verify = verify_checksum;
  auto h = codec::prog::parse_header(bytes, verify_checksum);
  if (!h.ok()) return h.take_error();
  const int nl = static_cast<int>(h->lods.size());
  if (lod >= nl)
    return make_error(ErrorCode::kInvalidInput, fmt::format("LOD {} requested, the stream has {} (0..{})", lod, nl, nl - 1));
  st.stop_after = lod < 0 ? -1 : lod + 1;
  TESSERA_TRY(st.advance(bytes));
  if (st.done_lods == 0)
    return make_error(ErrorCode::kTruncated, fmt::format("stream ends at byte {}, inside the base mesh (LOD 0 ends at {})",
                                                         bytes.size(), h->lods[0].end_offset));
  if (info) {
    info->lod = st.done_lods - 1;
    info->lods = nl;
    info->truncated = bytes.size() < h->lods.back().end_offset &&
                      (lod < 0 || st.done_lods - 1 < lod);
  }
  return codec::prog::to_mesh(st.topo, st.quant);
}

}  // namespace tessera
