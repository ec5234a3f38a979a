// Internal to the progressive codec: the dynamic triangle mesh both the encoder's replay and the decoder run,
// the canonical ring of a vertex, the vertex split, and the context models shared bit for bit by encoder and
// decoder. Nothing here is public API.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "tessera/codec/prediction.h"
#include "tessera/codec/quantization.h"
#include "tessera/codec/progressive/progressive.h"
#include "tessera/core/mesh.h"
#include "tessera/core/result.h"
#include "tessera/entropy/range_coder.h"

namespace tessera::codec::prog {

constexpr std::uint32_t kMaxRing = 32;  // a vertex with more faces is never split or collapsed
constexpr std::uint32_t kNoVertex = 0xFFFFFFFFu;
// Collapse method: in the centroid of a new vertex's ring the split vertex v counts 1.5 times (u was collapsed
// onto v because the edge was cheap, so u tends to lie near v); dev corpus 266851 B against 268385 B at weight 1.
constexpr double kSplitVertexExtraWeight = 0.5;
constexpr std::size_t kFixedHeader = 40;
constexpr std::size_t kTableHead = 8;  // u32 number of LODs, f32 diagonal
constexpr std::uint32_t kMaxLods = 4096;

// Faces never die in the decoder; the encoder's simplifier removes faces by taking them out of `vf`.
struct Topo {
  std::vector<std::array<std::uint32_t, 3>> tri;
  std::vector<std::vector<std::uint32_t>> vf;  // vertex -> incident live faces
  std::vector<IVec3> q;                        // quantized positions

  std::uint32_t add_face(std::uint32_t a, std::uint32_t b, std::uint32_t c) {
    const auto f = static_cast<std::uint32_t>(tri.size());
    tri.push_back({a, b, c});
    vf[a].push_back(f);
    if (b != a) vf[b].push_back(f);
    if (c != a && c != b) vf[c].push_back(f);
    return f;
  }
};

struct Ring {
  std::uint32_t k = 0;
  std::uint32_t v[kMaxRing];  // ring vertices, r_0 = the smallest id, then following the orientation
  std::uint32_t f[kMaxRing];  // f[i] = face (v, r_i, r_{i+1})
};

// True when v is "clean": 3 <= faces <= kMaxRing, v once in each, the faces form one closed fan in which every
// ring vertex occurs once (so every edge at v has exactly two faces, oriented consistently). Fills the ring.
inline bool ring_of(const Topo& m, std::uint32_t v, Ring& r) {
  const auto& fl = m.vf[v];
  const std::uint32_t k = static_cast<std::uint32_t>(fl.size());
  if (k < 3 || k > kMaxRing) return false;
  std::uint32_t a[kMaxRing], b[kMaxRing];
  std::uint32_t start = 0;
  for (std::uint32_t i = 0; i < k; ++i) {
    const auto& t = m.tri[fl[i]];
    int at = -1, n = 0;
    for (int j = 0; j < 3; ++j)
      if (t[j] == v) at = j, ++n;
    if (n != 1) return false;
    a[i] = t[(at + 1) % 3];
    b[i] = t[(at + 2) % 3];
    if (a[i] == b[i]) return false;
    for (std::uint32_t j = 0; j < i; ++j)
      if (a[j] == a[i]) return false;
    if (a[i] < a[start]) start = i;
  }
  std::uint32_t cur = start;
  r.k = k;
  for (std::uint32_t s = 0; s < k; ++s) {
    r.v[s] = a[cur];
    r.f[s] = fl[cur];
    const std::uint32_t want = b[cur];
    if (s + 1 == k) return want == a[start];
    if (want == a[start]) return false;  // closed too early: several fans
    std::uint32_t nxt = k;
    for (std::uint32_t j = 0; j < k; ++j)
      if (a[j] == want) { nxt = j; break; }
    if (nxt == k) return false;  // open fan (boundary)
    cur = nxt;
  }
  return false;
}

inline void remove_face_from(std::vector<std::uint32_t>& l, std::uint32_t f) {
  for (std::size_t i = 0; i < l.size(); ++i)
    if (l[i] == f) {
      l[i] = l.back();
      l.pop_back();
      return;
    }
}

// Vertex split of v (ring r, clean) into v and the new vertex u (already allocated in vf/q): the faces
// f[a .. a+delta) take u instead of v, then faces (u, v, r_a) and (u, r_b, v) are added, b = a + delta mod k.
inline void split(Topo& m, std::uint32_t v, const Ring& r, std::uint32_t a, std::uint32_t delta, std::uint32_t u) {
  const std::uint32_t k = r.k;
  for (std::uint32_t s = 0; s < delta; ++s) {
    const std::uint32_t f = r.f[(a + s) % k];
    for (auto& x : m.tri[f])
      if (x == v) x = u;
    remove_face_from(m.vf[v], f);
    m.vf[u].push_back(f);
  }
  const std::uint32_t b = (a + delta) % k;
  m.add_face(u, v, r.v[a]);
  m.add_face(u, r.v[b], v);
}

// Context of a vertex's split bit: its degree and how far it sits from the plane of its ring (flat regions
// are simplified first, so they are split late and often).
inline std::uint32_t split_context(const Topo& m, std::uint32_t v, const Ring& r) {
  const std::uint32_t dctx = std::min<std::uint32_t>(r.k, 10) - 3;  // 0..7
  double cx = 0, cy = 0, cz = 0;
  for (std::uint32_t i = 0; i < r.k; ++i) {
    cx += m.q[r.v[i]][0];
    cy += m.q[r.v[i]][1];
    cz += m.q[r.v[i]][2];
  }
  const double inv = 1.0 / r.k;
  cx *= inv, cy *= inv, cz *= inv;
  double nx = 0, ny = 0, nz = 0, len = 0;
  for (std::uint32_t i = 0; i < r.k; ++i) {
    const auto& p = m.q[r.v[i]];
    const auto& s = m.q[r.v[(i + 1) % r.k]];
    const double ax = p[0] - cx, ay = p[1] - cy, az = p[2] - cz;
    const double bx = s[0] - cx, by = s[1] - cy, bz = s[2] - cz;
    nx += ay * bz - az * by;
    ny += az * bx - ax * bz;
    nz += ax * by - ay * bx;
    const double ex = p[0] - m.q[v][0], ey = p[1] - m.q[v][1], ez = p[2] - m.q[v][2];
    len += std::sqrt(ex * ex + ey * ey + ez * ez);
  }
  const double nn = std::sqrt(nx * nx + ny * ny + nz * nz);
  std::uint32_t fctx = 3;
  if (nn > 0 && len > 0) {
    const double h = std::fabs((m.q[v][0] - cx) * nx + (m.q[v][1] - cy) * ny + (m.q[v][2] - cz) * nz) / nn;
    const double rel = h / (len * inv);
    fctx = rel < 0.02 ? 0 : rel < 0.06 ? 1 : rel < 0.15 ? 2 : 3;
  }
  return dctx * 4 + fctx;
}

// Predicted start of a split's cut given its span: after a half-edge collapse u -> v the faces u had are
// stretched to v, so the ring vertices that were u's neighbours sit farther from v than v's own. The arc
// [a, a + delta] with the largest sum of distances to v (end points weighted 1/2) wins; ties go to the lower a.
inline std::uint32_t predict_start(const Topo& m, std::uint32_t v, const Ring& r, std::uint32_t delta) {
  double len[kMaxRing];
  for (std::uint32_t i = 0; i < r.k; ++i) {
    const double dx = m.q[r.v[i]][0] - m.q[v][0], dy = m.q[r.v[i]][1] - m.q[v][1], dz = m.q[r.v[i]][2] - m.q[v][2];
    len[i] = std::sqrt(dx * dx + dy * dy + dz * dz);
  }
  std::uint32_t best = 0;
  double best_score = -1;
  for (std::uint32_t a = 0; a < r.k; ++a) {
    double s = 0.5 * (len[a] + len[(a + delta) % r.k]);
    for (std::uint32_t j = 1; j < delta; ++j) s += len[(a + j) % r.k];
    if (s > best_score) best_score = s, best = a;
  }
  return best;
}

// Geometry of a new vertex u, coded in three steps with exact integer arithmetic on both sides. The ring's
// centroid c (optionally with one vertex `heavy` counted 1 + extra times) and normal n (sum of the cross
// products of consecutive ring vertices about c) give the dominant axis D of n; the two other axes are predicted by c (rounded) and coded first; then D is predicted from the
// plane through c with normal n, evaluated at the two decoded coordinates (a "tangent plane" prediction in the
// spirit of Alliez & Desbrun 2001's local frames, but without rotating the grid: lossless by construction).
struct RingFrame {
  double c[3] = {0, 0, 0};
  double n[3] = {0, 0, 0};
  int axis = 2;  // dominant axis of n
};

inline RingFrame ring_frame(const Topo& m, const Ring& ru, std::uint32_t heavy = kNoVertex, double extra = 0) {
  RingFrame fr;
  for (std::uint32_t i = 0; i < ru.k; ++i)
    for (int c = 0; c < 3; ++c) fr.c[c] += m.q[ru.v[i]][c];
  double wsum = ru.k;
  if (heavy != kNoVertex) {
    for (int c = 0; c < 3; ++c) fr.c[c] += extra * m.q[heavy][c];
    wsum += extra;
  }
  for (double& x : fr.c) x /= wsum;
  for (std::uint32_t i = 0; i < ru.k; ++i) {
    const auto& p = m.q[ru.v[i]];
    const auto& s = m.q[ru.v[(i + 1) % ru.k]];
    const double ax = p[0] - fr.c[0], ay = p[1] - fr.c[1], az = p[2] - fr.c[2];
    const double bx = s[0] - fr.c[0], by = s[1] - fr.c[1], bz = s[2] - fr.c[2];
    fr.n[0] += ay * bz - az * by;
    fr.n[1] += az * bx - ax * bz;
    fr.n[2] += ax * by - ay * bx;
  }
  const double a0 = std::fabs(fr.n[0]), a1 = std::fabs(fr.n[1]), a2 = std::fabs(fr.n[2]);
  fr.axis = a0 >= a1 && a0 >= a2 ? 0 : (a1 >= a2 ? 1 : 2);
  return fr;
}

inline std::int32_t round_to_grid(double x, std::int32_t max_code) {
  if (!(x > 0)) return 0;
  if (x >= max_code) return max_code;
  return static_cast<std::int32_t>(std::floor(x + 0.5));
}

// Prediction of the tangent coordinate `axis` (!= fr.axis): the centroid.
inline std::int32_t predict_tangent(const RingFrame& fr, int axis, std::int32_t max_code) {
  return round_to_grid(fr.c[axis], max_code);
}

// Prediction of the dominant coordinate from the plane, given the two decoded tangent coordinates in q.
inline std::int32_t predict_normal(const RingFrame& fr, const IVec3& q, std::int32_t max_code) {
  const int d = fr.axis, a = (d + 1) % 3, b = (d + 2) % 3;
  if (fr.n[d] == 0) return round_to_grid(fr.c[d], max_code);
  const double x = fr.c[d] - (fr.n[a] * (q[a] - fr.c[a]) + fr.n[b] * (q[b] - fr.c[b])) / fr.n[d];
  return round_to_grid(x, max_code);
}

// Context of a new vertex's residuals: the bit length of the ring's mean distance to its centroid (the
// residual scales with the local edge length, which shrinks from batch to batch).
inline int residual_context(const Topo& m, const Ring& ru, const RingFrame& fr) {
  double s = 0;
  for (std::uint32_t i = 0; i < ru.k; ++i) {
    const double dx = m.q[ru.v[i]][0] - fr.c[0], dy = m.q[ru.v[i]][1] - fr.c[1], dz = m.q[ru.v[i]][2] - fr.c[2];
    s += std::sqrt(dx * dx + dy * dy + dz * dz);
  }
  const auto mean = static_cast<std::uint32_t>(std::min(s / ru.k, 1e9));
  return std::min(entropy::bit_length(mean), 15);
}

// A new vertex's position against its ring frame, shared by the collapse and removal methods: the two tangent
// axes (predicted by the ring centroid), then the normal axis (predicted by the tangent plane at the decoded
// tangent coordinates), each residual with res[0 tangent | 1 normal][ctx]. `res` is an SIntModel[2][N] array.
template <class Res>
inline void encode_ring_position(Res& res, entropy::RangeEncoder& enc, const RingFrame& fr, int ctx, const IVec3& q,
                                 std::int32_t max_code) {
  for (int k = 1; k <= 2; ++k) {
    const int ax = (fr.axis + k) % 3;
    res[0][ctx].encode(enc, q[ax] - predict_tangent(fr, ax, max_code));
  }
  res[1][ctx].encode(enc, q[fr.axis] - predict_normal(fr, q, max_code));
}
// Decodes what encode_ring_position wrote into q; false (with `bad` the offending value) when a coordinate
// leaves the grid [0, max_code].
template <class Res>
inline bool decode_ring_position(Res& res, entropy::RangeDecoder& dec, const RingFrame& fr, int ctx,
                                 std::int32_t max_code, IVec3& q, std::int64_t& bad) {
  q = {0, 0, 0};
  for (int k = 1; k <= 3; ++k) {
    const int ax = k == 3 ? fr.axis : (fr.axis + k) % 3;
    const std::int32_t pred = k == 3 ? predict_normal(fr, q, max_code) : predict_tangent(fr, ax, max_code);
    const std::int64_t x = static_cast<std::int64_t>(pred) + res[k == 3 ? 1 : 0][ctx].decode(dec);
    if (x < 0 || x > max_code) {
      bad = x;
      return false;
    }
    q[ax] = static_cast<std::int32_t>(x);
  }
  return true;
}

// The batches interleave connectivity and geometry in one range-coded stream; their bytes are attributed in the
// proportion of the two side streams (same decisions coded separately, for the statistics only).
inline void attribute_batch_bytes(std::uint64_t batch_bytes, double side_conn, double side_geom,
                                  std::uint64_t& conn_bytes, std::uint64_t& geom_bytes) {
  const double side_all = side_conn + side_geom;
  const auto c = static_cast<std::uint64_t>(
      std::llround(side_all > 0 ? static_cast<double>(batch_bytes) * side_conn / side_all : 0.0));
  conn_bytes += c;
  geom_bytes += batch_bytes - std::min(c, batch_bytes);
}

// The start offset off in [0, k) as a folded signed value: 0, -1, +1, -2, +2, ... (z in [0, k)), so that the
// predicted start and its neighbours get the small codes whatever k is.
inline std::uint32_t fold_offset(std::uint32_t off, std::uint32_t k) {
  const std::int32_t s = off < (k + 1) / 2 ? static_cast<std::int32_t>(off) : static_cast<std::int32_t>(off) - static_cast<std::int32_t>(k);
  return s > 0 ? static_cast<std::uint32_t>(2 * s) : static_cast<std::uint32_t>(-2 * s - (s < 0 ? 1 : 0));
}
inline std::uint32_t unfold_offset(std::uint32_t z, std::uint32_t k) {
  const std::int64_t s = (z & 1u) ? -static_cast<std::int64_t>((z + 1) / 2) : static_cast<std::int64_t>(z / 2);
  return static_cast<std::uint32_t>((s % static_cast<std::int64_t>(k) + k) % k);
}

struct Models {
  entropy::BitModel sel[32];
  entropy::SymbolModel<5> start[12];  // by min(span, 11)
  entropy::SymbolModel<5> span[kMaxRing + 1];
  entropy::SIntModel<26, 3> res[2][16];  // [tangent, normal] x residual_context
};

inline Mesh to_mesh(const Topo& m, const Quantizer& quant) {
  Mesh out;
  out.reserve_vertices(m.q.size());
  for (const auto& p : m.q)
    out.add_vertex({quant.dequantize(static_cast<std::uint32_t>(p[0]), 0),
                    quant.dequantize(static_cast<std::uint32_t>(p[1]), 1),
                    quant.dequantize(static_cast<std::uint32_t>(p[2]), 2)});
  out.reserve_faces(m.tri.size(), 3 * m.tri.size());
  for (const auto& t : m.tri) out.add_triangle(t[0], t[1], t[2]);
  return out;
}

// progressive_decoder.cpp; the encoder uses them to replay exactly what the decoder will see.
Result<ProgressiveHeader> parse_header(std::span<const std::uint8_t> bytes, bool verify_checksum);
std::uint32_t header_crc(std::span<const std::uint8_t> bytes, std::size_t header_end);
Status decode_base(std::span<const std::uint8_t> payload, const Quantizer& quant, std::uint32_t nv, std::uint32_t nf,
                   Topo& out);

// progressive_encoder.cpp: writes the fixed header (method in byte 17), the LOD table (fills the offsets of
// `lods`) and the payloads; both methods.
Result<std::string> assemble_stream(std::uint32_t nv, std::uint32_t nf, const Quantizer& quant, float diagonal,
                                    ProgressiveMethod method, std::vector<LodInfo>& lods,
                                    const std::vector<std::string>& payloads, std::size_t& header_end);

// Step (1) of both encoders: the input's triangles over its positions on the quantization grid.
Topo quantized_topo(const Mesh& mesh, const Quantizer& quant);

// Step (5) of both encoders: the LOD table, each LOD measured against the full mesh `reference` with the metric
// module (`samples` per direction, exact, one thread; no measure when samples == 0 or the reference is empty).
class LodMeter {
 public:
  LodMeter(const Mesh& reference, const Quantizer& quant, int samples)
      : reference_(reference), quant_(quant), measure_(samples > 0 && reference.num_faces() > 0), samples_(samples) {}
  // Appends t's counts and, when `measured`, its Hausdorff distance to the reference (else 0).
  Status add(const Topo& t, bool measured);
  std::vector<LodInfo>& lods() { return lods_; }
  double seconds() const { return seconds_; }

 private:
  const Mesh& reference_;
  const Quantizer& quant_;
  bool measure_;
  int samples_;
  std::vector<LodInfo> lods_;
  double seconds_ = 0;
};

// Steps (3)-(4) of both encoders: the vertices of `work` not `dead` and its `alive` faces, coded by the
// Edgebreaker encoder (the payload of LOD 0, its connectivity/geometry bytes), then decoded back exactly as the
// decoder will (`mirror`, the replica the batches are replayed against) with the id maps between the replica
// and the input (in2dec[v] = kNoVertex for vertices outside the base).
struct EncodedBase {
  std::string payload;
  std::uint64_t conn_bytes = 0, geom_bytes = 0;
  Topo mirror;
  std::vector<std::uint32_t> dec2in, in2dec;
};
Result<EncodedBase> encode_base(const Topo& work, std::span<const IVec3> q_in, std::span<const std::uint8_t> dead,
                                std::span<const std::uint8_t> alive_faces, const Quantizer& quant);

}  // namespace tessera::codec::prog
