// Internal to the progressive codec: the dynamic triangle mesh both the encoder's replay and the decoder run,
// the canonical ring of a vertex, the vertex split, and the context models shared bit for bit by encoder and
// decoder. Nothing here is public API.
#pragma once

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "tessera/codec/lifting.h"
#include "tessera/codec/prediction.h"
#include "tessera/codec/quantization.h"
#include "tessera/codec/progressive/progressive.h"
#include "tessera/core/mesh.h"
#include "tessera/core/result.h"
#include "tessera/entropy/bytes.h"
#include "tessera/entropy/range_coder.h"
#include "tessera/metric/bvh.h"

namespace tessera::codec::prog {

constexpr std::uint32_t kMaxRing = 32;  // a vertex with more faces is never split or collapsed
constexpr std::uint32_t kNoVertex = 0xFFFFFFFFu;
// Collapse method: in the centroid of a new vertex's ring the split vertex v counts 4 times (u was collapsed
// onto v because the edge was cheap, so u tends to lie near v); dev corpus 266851 B against 268385 B at weight 1
// with the plain centroid prediction; with the fitted blend of ring_frame: extra 0.5 / 1 / 2 / 3 / 4 / 7 ->
// 255970 / 255345 / 254536 / 254029 / 254407 / 260667 B.
constexpr double kSplitVertexExtraWeight = 3.0;
// Fixed header: magic, version, codec, flags, method, bits, origin, side, diagonal, CRC-16 at bytes 29-30; the
// varint counts (vertices, faces, LODs), the stream length and the LOD table follow (docs/progressive.md).
constexpr std::size_t kFixedHeader = 31;
constexpr std::size_t kHeaderCrcAt = 29;
constexpr std::uint32_t kMaxLods = 4096;
// Every LOD payload opens with a checksum of the rest of it: CRC-16 (CCITT polynomial 0x1021, init 0xFFFF) when the
// LOD (checksum included) is at most kSmallLod bytes, else CRC-32. Both detect every error burst of at most 16
// bits, so every single flipped byte; the record's size, which precedes the checksum, says which.
constexpr std::size_t kSmallLod = 256;
inline std::size_t lod_crc_bytes(std::uint64_t lod_size) { return lod_size <= kSmallLod ? 2 : 4; }
// Checksum bytes for a payload of `payload` bytes (then lod_crc_bytes(payload + result) == result).
inline std::size_t lod_crc_bytes_for_payload(std::uint64_t payload) { return payload + 2 <= kSmallLod ? 2 : 4; }
inline std::uint32_t lod_checksum(const std::uint8_t* p, std::size_t n, std::size_t crc_bytes) {
  return crc_bytes == 2 ? entropy::crc16_ccitt(p, n) : entropy::crc32(p, n);
}

// LOD table Hausdorff code: 0 = exactly 0 (or no diagonal); c >= 1 stands for
// diagonal * 2^((c - 1) / kHausdorffSteps - kHausdorffLog2Min), steps of 2^(1/32) (2.2 %) from 2^-48 to 2^16
// times the diagonal (c <= kHausdorffMaxCode). The encoder stores the smallest code whose value is >= the measured
// distance, so the stored value never understates it (decode --max-error stays conservative). The table stores
// LOD 0's code as a varint and every later one as a zigzag fall from the previous LOD's code, Exp-Golomb coded
// (append_lod_table_bits).
constexpr double kHausdorffSteps = 32.0;
constexpr double kHausdorffLog2Min = 48.0;
constexpr std::uint16_t kHausdorffMaxCode = 64 * 32 + 1;
inline float hausdorff_from_code(std::uint16_t code, float diagonal) {
  if (code == 0 || !(diagonal > 0)) return 0.0f;
  return static_cast<float>(static_cast<double>(diagonal) *
                            std::exp2((code - 1) / kHausdorffSteps - kHausdorffLog2Min));
}
inline std::uint16_t hausdorff_code(float h, float diagonal) {
  if (!(h > 0) || !(diagonal > 0)) return 0;
  const double rel = static_cast<double>(h) / static_cast<double>(diagonal);
  double c = std::ceil((std::log2(rel) + kHausdorffLog2Min) * kHausdorffSteps) + 1;
  c = std::clamp(c, 1.0, static_cast<double>(kHausdorffMaxCode));
  auto code = static_cast<std::uint16_t>(c);
  while (code < kHausdorffMaxCode && hausdorff_from_code(code, diagonal) < h) ++code;
  while (code > 1 && hausdorff_from_code(static_cast<std::uint16_t>(code - 1), diagonal) >= h) --code;
  return code;
}
inline std::uint64_t zigzag_fall(int prev_code, int code) {
  const int d = prev_code - code;
  return d >= 0 ? 2 * static_cast<std::uint64_t>(d) : 2 * static_cast<std::uint64_t>(-static_cast<std::int64_t>(d)) - 1;
}

// The LOD table after LOD 0's entry (u8 precision, varint code; docs/progressive.md "Stream format"), for streams
// of L >= 3 LODs: bit-packed, most significant bit first, zero-padded to a byte. 2 bits: the Exp-Golomb order g
// (0..3) of the code falls; then per LOD 0 < k < L-1: ExpGolomb_g(zigzag_fall(c_{k-1}, c_k)) and
// ExpGolomb_0(p_k - p_{k-1}). The last LOD is implied: code 0, precision = the stream's bits. (L <= 2: nothing.)
// Exp-Golomb of order g: x = v + 2^g written as (bit width of x - 1 - g) zeros, then x in its bit width.
constexpr int kLodTableMaxOrder = 3;
constexpr int kLodTableMaxZeros = 24;  // longest Exp-Golomb prefix a valid table can hold (v < 2^24)
inline std::size_t exp_golomb_bits(std::uint64_t v, int g) {
  const auto w = static_cast<std::size_t>(std::bit_width(v + (std::uint64_t{1} << g))) - 1;
  return 2 * w + 1 - static_cast<std::size_t>(g);
}
// codes[k], precisions[k] per LOD; codes.back() must be 0 and precisions.back() the stream's bits (the caller's
// check). Appends the bit-packed part to `out`.
inline void append_lod_table_bits(std::string& out, std::span<const std::uint16_t> codes, std::span<const int> precisions) {
  const std::size_t L = codes.size();
  if (L < 3) return;
  std::vector<std::uint64_t> falls;
  for (std::size_t k = 1; k + 1 < L; ++k) falls.push_back(zigzag_fall(codes[k - 1], codes[k]));
  int best_g = 0;
  std::size_t best = SIZE_MAX;
  for (int g = 0; g <= kLodTableMaxOrder; ++g) {
    std::size_t n = 0;
    for (const std::uint64_t f : falls) n += exp_golomb_bits(f, g);
    if (n < best) best = n, best_g = g;
  }
  std::uint32_t acc = 0;
  int used = 0;
  auto put = [&](std::uint64_t value, int nbits) {
    for (int i = nbits - 1; i >= 0; --i) {
      acc = (acc << 1) | static_cast<std::uint32_t>((value >> i) & 1u);
      if (++used == 8) out.push_back(static_cast<char>(acc)), acc = 0, used = 0;
    }
  };
  auto put_eg = [&](std::uint64_t v, int g) {
    const std::uint64_t x = v + (std::uint64_t{1} << g);
    const int w = static_cast<int>(std::bit_width(x)) - 1;
    put(0, w - g);
    put(x, w + 1);
  };
  put(static_cast<std::uint64_t>(best_g), 2);
  for (std::size_t k = 1; k + 1 < L; ++k) {
    put_eg(falls[k - 1], best_g);
    put_eg(static_cast<std::uint64_t>(precisions[k] - precisions[k - 1]), 0);
  }
  if (used > 0) out.push_back(static_cast<char>(acc << (8 - used)));
}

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

// Context of a vertex's split bit: its degree, how far it sits from the plane of its ring (flat regions are
// simplified first, so they are split late and often), how far the ring's centroid lies from it in the tangent
// plane over the mean edge length (a vertex that absorbed a collapse has a ring elongated towards the lost
// vertex: < 0.1, < 0.25, more) and how many of its ring vertices the batch has already excluded, i.e. that are
// neighbours of an earlier split of the batch (0, 1, 2+: the collapses of a pass cluster, so a split has split
// vertices two rings away). `excluded_ring` is that count. Measured (split bits, fandisk / bunny00, adaptive
// estimate): degree x flatness 12890 / 69835; + excluded 12265 / 65645; + elongation 12207 / 65181; + the
// ring vertices not yet decided 12240 / 65265.
constexpr std::uint32_t kSplitContexts = 32 * 9;
inline std::uint32_t split_context(const Topo& m, std::uint32_t v, const Ring& r, std::uint32_t excluded_ring) {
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
  std::uint32_t fctx = 3, ectx = 0;
  if (nn > 0 && len > 0) {
    const double dx = cx - m.q[v][0], dy = cy - m.q[v][1], dz = cz - m.q[v][2];
    const double dn = dx * nx + dy * ny + dz * nz;
    const double rel = std::fabs(dn) / nn / (len * inv);
    fctx = rel < 0.02 ? 0 : rel < 0.06 ? 1 : rel < 0.15 ? 2 : 3;
    const double w = dn / (nn * nn);
    const double tx = dx - w * nx, ty = dy - w * ny, tz = dz - w * nz;
    const double el = std::sqrt(tx * tx + ty * ty + tz * tz) / (len * inv);
    ectx = el < 0.1 ? 0 : el < 0.25 ? 1 : 2;
  }
  return ((dctx * 4 + fctx) * 3 + std::min<std::uint32_t>(excluded_ring, 2)) * 3 + ectx;
}

// The starts of a split's cut given its span, most likely first: after a half-edge collapse u -> v the faces u
// had are stretched to v, so the ring vertices that were only u's neighbours sit farther from v than v's own,
// while the two cut vertices (the apexes of the collapsed faces, neighbours of both) sit closer than either. The
// arc [a, a + delta] scores the sum of the distances to v of its inner vertices plus kCutEndWeight times those of
// its two ends; `order` gets the k starts by decreasing score, ties to the lower a. The stream codes the rank of
// the true start in that order. Measured (cut start bits per split, fandisk / bunny00): offset from the best arc
// with end weight +1/2 (the former coding) 2.43 / 2.04; rank instead of offset 2.31; rank with end weight 0 /
// -1/4 / -1/2 / -3/4 / -1: 2.04 / 1.99 / 1.99 / 2.00 / 2.04 (fandisk), 1.65 (bunny00, -1/2 and -3/4).
constexpr double kCutEndWeight = -0.5;
inline void start_order(const Topo& m, std::uint32_t v, const Ring& r, std::uint32_t delta,
                        std::uint32_t order[kMaxRing]) {
  double len[kMaxRing], score[kMaxRing];
  for (std::uint32_t i = 0; i < r.k; ++i) {
    const double dx = m.q[r.v[i]][0] - m.q[v][0], dy = m.q[r.v[i]][1] - m.q[v][1], dz = m.q[r.v[i]][2] - m.q[v][2];
    len[i] = std::sqrt(dx * dx + dy * dy + dz * dz);
  }
  for (std::uint32_t a = 0; a < r.k; ++a) {
    double s = kCutEndWeight * (len[a] + len[(a + delta) % r.k]);
    for (std::uint32_t j = 1; j < delta; ++j) s += len[(a + j) % r.k];
    score[a] = s;
    order[a] = a;
  }
  // Insertion sort (k <= 32), stable: equal scores keep the lower start first.
  for (std::uint32_t i = 1; i < r.k; ++i) {
    const std::uint32_t x = order[i];
    std::uint32_t j = i;
    while (j > 0 && score[order[j - 1]] < score[x]) {
      order[j] = order[j - 1];
      --j;
    }
    order[j] = x;
  }
}

// Geometry of a new vertex u (both methods), exact in integers on both sides. From u's ring (all decoded):
// - the ring's centroid c (optionally with one vertex `heavy`, the collapse method's split vertex v, counted
//   1 + extra times) and normal n (sum of the cross products of consecutive ring vertices about c);
// - the prediction p = c + alpha * T(heavy - c) + beta * h * n/|n|, where T projects onto the tangent plane and h
//   is a curvature term from the 2-ring: minus the mean, over the ring vertices r_i, of the normal component of
//   r_i's umbrella vector (centroid of r_i's own ring without u, minus r_i) — on a sphere the ring's centroid
//   sits below the surface by about what the neighbours' umbrellas point inwards (the 2-ring correction of
//   butterfly-style schemes, Dyn, Levin & Gregory 1990, reduced to one fitted weight). alpha and beta are fitted
//   backwards: least squares over the vertices already coded (each sample scaled by its ring's size, clipped), so
//   encoder and decoder hold the same weights without side information — the single-rate coder's per-mesh blend
//   (prediction.cpp), adapted sample by sample; the beta term is gated off per class of |h| where it has been
//   costing more than it saves (PositionModels);
// - the residual q - round(p) rotated so that n maps onto slot 0 (two plane rotations of three integer lifting
//   shears each, Daubechies & Sweldens 1998, so the decoder inverts it exactly), slot 0 coded with the normal
//   models, slots 1-2 with the tangential ones;
// - context: the bit length of the ring's mean distance to c (edges shrink from batch to batch); warm-up bit
//   models (entropy::WarmBitModel, as the single-rate coder). Contexts from the ring vertices' own residual
//   sizes (+0.4 %) or from |h| (+0.1 %) measured larger on the dev corpus.
struct RingFrame {
  double c[3] = {0, 0, 0};
  double n[3] = {0, 0, 0};  // unit normal (0 when degenerate)
  double t[3] = {0, 0, 0};  // tangential part of heavy - c (0 without a heavy vertex)
  double h = 0;             // 2-ring curvature term
  double scale = 1;         // ring's mean distance to c (>= 1)
  std::uint32_t self = kNoVertex;  // the new vertex (the last one of the mesh)
  double pg[3] = {0, 0, 0};  // mean of the ring parallelograms r_i + r_i+1 - o_i (when npg > 0)
  int npg = 0;               // parallelograms in pg
  double pspread = 0;        // mean distance of the single parallelograms to pg, over scale
  std::int32_t rc[3][kMaxRing];  // the ring vertices' coordinates per world axis (snap candidates)
  std::uint32_t nrc = 0;
};

// The ring parallelograms of a new vertex (both methods): for every ring edge (r_i, r_i+1) whose other face
// (r_i+1, r_i, o) is the only face across it (a manifold, consistently oriented edge), r_i + r_i+1 - o — Touma &
// Gotsman's (1998) rule applied from outside the ring, exact on a planar regular lattice. Fills pg (their mean),
// npg and pspread (their mean distance to pg over the ring's scale: small where the surface is flat and the
// triangulation regular). Scans at most kMaxScan faces per edge (hubs are skipped), reads no position of the new
// vertex (the encoder's replica already holds it, the decoder's does not).
inline void ring_parallelograms(const Topo& m, const Ring& ru, RingFrame& fr) {
  constexpr std::size_t kMaxScan = 64;
  double ps[3] = {0, 0, 0}, one[kMaxRing][3];
  int np = 0;
  for (std::uint32_t i = 0; i < ru.k; ++i) {
    const std::uint32_t a = ru.v[i], b = ru.v[(i + 1) % ru.k];
    const auto& la = m.vf[a];
    const auto& lb = m.vf[b];
    const auto& l = la.size() <= lb.size() ? la : lb;
    if (l.size() > kMaxScan) continue;
    std::uint32_t o = kNoVertex;
    int cnt = 0;
    for (const std::uint32_t f : l) {
      if (f == ru.f[i]) continue;
      const auto& t = m.tri[f];
      bool ha = false, hb = false;
      for (int j = 0; j < 3; ++j) ha |= t[j] == a, hb |= t[j] == b;
      if (!ha || !hb) continue;
      ++cnt;
      for (int j = 0; j < 3; ++j)
        if (t[j] == b && t[(j + 1) % 3] == a) o = t[(j + 2) % 3];
    }
    if (cnt != 1 || o == kNoVertex || o == a || o == b || o == fr.self) continue;
    const auto& pa = m.q[a];
    const auto& pb = m.q[b];
    const auto& po = m.q[o];
    for (int c = 0; c < 3; ++c) {
      one[np][c] = static_cast<double>(pa[c]) + pb[c] - po[c];
      ps[c] += one[np][c];
    }
    ++np;
  }
  fr.npg = np;
  if (np > 0) {
    for (int c = 0; c < 3; ++c) fr.pg[c] = ps[c] / np;
    double sp = 0;
    for (int i = 0; i < np; ++i) {
      double d2 = 0;
      for (int c = 0; c < 3; ++c) d2 += (one[i][c] - fr.pg[c]) * (one[i][c] - fr.pg[c]);
      sp += std::sqrt(d2);
    }
    fr.pspread = sp / np / fr.scale;
  }
}

inline RingFrame ring_frame(const Topo& m, const Ring& ru, std::uint32_t heavy = kNoVertex, double extra = 0) {
  RingFrame fr;
  fr.self = static_cast<std::uint32_t>(m.q.size() - 1);
  fr.nrc = ru.k;
  for (std::uint32_t i = 0; i < ru.k; ++i)
    for (int c = 0; c < 3; ++c) fr.rc[c][i] = m.q[ru.v[i]][c];
  for (std::uint32_t i = 0; i < ru.k; ++i) {
    for (int c = 0; c < 3; ++c) fr.c[c] += m.q[ru.v[i]][c];
  }
  double wsum = ru.k;
  if (heavy != kNoVertex) {
    for (int c = 0; c < 3; ++c) fr.c[c] += extra * m.q[heavy][c];
    wsum += extra;
  }
  for (double& x : fr.c) x /= wsum;
  double nn[3] = {0, 0, 0}, s = 0;
  for (std::uint32_t i = 0; i < ru.k; ++i) {
    const auto& p = m.q[ru.v[i]];
    const auto& q = m.q[ru.v[(i + 1) % ru.k]];
    const double ax = p[0] - fr.c[0], ay = p[1] - fr.c[1], az = p[2] - fr.c[2];
    const double bx = q[0] - fr.c[0], by = q[1] - fr.c[1], bz = q[2] - fr.c[2];
    nn[0] += ay * bz - az * by;
    nn[1] += az * bx - ax * bz;
    nn[2] += ax * by - ay * bx;
    s += std::sqrt(ax * ax + ay * ay + az * az);
  }
  fr.scale = std::max(1.0, s / ru.k);
  const double len = std::sqrt(nn[0] * nn[0] + nn[1] * nn[1] + nn[2] * nn[2]);
  if (!(len > 0)) return fr;
  for (int c = 0; c < 3; ++c) fr.n[c] = nn[c] / len;
  if (heavy != kNoVertex) {
    double d[3], dn = 0;
    for (int c = 0; c < 3; ++c) d[c] = m.q[heavy][c] - fr.c[c], dn += d[c] * fr.n[c];
    for (int c = 0; c < 3; ++c) fr.t[c] = d[c] - dn * fr.n[c];
  }
  // 2-ring: the umbrella vectors of the ring vertices whose rings are clean, without the new vertex.
  Ring rr;
  double hs = 0;
  int hn = 0;
  for (std::uint32_t i = 0; i < ru.k; ++i) {
    const std::uint32_t w = ru.v[i];
    if (!ring_of(m, w, rr)) continue;
    double u[3] = {0, 0, 0};
    std::uint32_t cnt = 0;
    for (std::uint32_t j = 0; j < rr.k; ++j) {
      if (rr.v[j] == fr.self) continue;
      for (int c = 0; c < 3; ++c) u[c] += m.q[rr.v[j]][c];
      ++cnt;
    }
    if (cnt < 2) continue;
    double dot = 0;
    for (int c = 0; c < 3; ++c) dot += (u[c] / cnt - m.q[w][c]) * fr.n[c];
    hs += dot;
    ++hn;
  }
  if (hn > 0) fr.h = -hs / hn;
  ring_parallelograms(m, ru, fr);
  return fr;
}

inline std::int32_t round_to_grid(double x, std::int32_t max_code) {
  if (!(x > 0)) return 0;
  if (x >= max_code) return max_code;
  return static_cast<std::int32_t>(std::floor(x + 0.5));
}

// Exact integer rotation of a residual onto the frame whose slot 0 is the unit normal n (the shears: lifting.h).
struct LiftRotation : LiftingRotation {
  static std::int32_t fixed(double x) { return static_cast<std::int32_t>(std::llround(x * (1 << kLiftFrac))); }
  explicit LiftRotation(const double n[3]) {
    double x = n[0], y = n[1];
    const double z = n[2];
    if (x < 0) flip = true, x = -x, y = -y;
    const double rho = std::sqrt(x * x + y * y);
    if (rho > 0) {
      const double c = x / rho, s = y / rho;  // rotate by -theta1, theta1 in [-90, 90] degrees
      t1 = fixed(s / (1 + c));
      s1 = fixed(s);
    }
    const double r2 = std::sqrt(rho * rho + z * z);
    if (r2 > 0) {
      const double c = rho / r2, s = z / r2;
      t2 = fixed(s / (1 + c));
      s2 = fixed(s);
    }
  }
};

// Context of a new vertex's residuals: the bit length of the ring's mean distance to its centroid.
// On a coarse grid (shift s > 0, residuals in units of 2^s steps): the bit length of the mean distance in those units.
inline int residual_context(const Topo&, const Ring&, const RingFrame& fr, int shift = 0) {
  return std::min(entropy::bit_length(static_cast<std::uint32_t>(std::min(std::ldexp(fr.scale, -shift), 1e9))), 15);
}

// Models and backward-fitted state of the ring-position coder (both methods; persists from batch to batch).
struct PositionModels {
  entropy::SIntModel<26, 3, entropy::WarmBitModel> res[2][16];  // [normal, tangent] x residual_context
  double st_xy = 0, st_xx = 1e-3, sn_xy = 0, sn_xx = 1e-3;  // least-squares sums of the two blend weights
  // Per class of |h| / scale: decayed sums of log2(1 + |normal residual|) with and without the beta term; the
  // term is dropped in a class where it has been costing more (creases, where h says nothing: fandisk).
  double cost_on[4] = {0, 0, 0, 0}, cost_off[4] = {0, 0, 0, 0};
  static constexpr double kGateDecay = 0.995;
  static constexpr int kPgClasses = 4;

  static int h_class(const RingFrame& fr) {
    const double r = std::fabs(fr.h) / fr.scale;
    return r < 0.02 ? 0 : r < 0.06 ? 1 : r < 0.15 ? 2 : 3;
  }
  double alpha() const { return std::clamp(st_xy / st_xx, -0.5, 1.0); }
  double beta() const { return std::clamp(sn_xy / sn_xx, -0.5, 2.0); }
  // Parallelogram blend (ring_parallelograms): p2 = p1 + gamma_n (pg - p1)_n + gamma_t (pg - p1)_t, p1 the ring
  // fit above, both weights fitted by least squares over the vertices with parallelograms (clipped samples, as
  // alpha); per class of pspread (4 classes), decayed costs sum log2(1 + |q - round(p)|) of p1 and p2 pick the
  // cheaper so far on both sides (as the beta gate). Vertices without parallelograms keep p1.
  double gn_xy = 0, gn_xx = 1e-3, gt_xy = 0, gt_xx = 1e-3;
  double pcost[kPgClasses][2] = {};
  static int pg_class(const RingFrame& fr) {
    return fr.pspread < 0.05 ? 0 : fr.pspread < 0.15 ? 1 : fr.pspread < 0.4 ? 2 : 3;
  }
  double gamma_n() const { return std::clamp(gn_xy / gn_xx, -0.5, 1.5); }
  double gamma_t() const { return std::clamp(gt_xy / gt_xx, -0.5, 1.5); }
  void ring_fit(const RingFrame& fr, double p[3]) const {
    const int g = h_class(fr);
    const double a = alpha(), b = cost_off[g] < cost_on[g] ? 0.0 : beta();
    for (int c = 0; c < 3; ++c) p[c] = fr.c[c] + a * fr.t[c] + b * fr.h * fr.n[c];
  }
  void blend(const RingFrame& fr, const double p1[3], double p[3]) const {
    double d[3], dn = 0;
    for (int c = 0; c < 3; ++c) d[c] = fr.pg[c] - p1[c], dn += d[c] * fr.n[c];
    const double wn = gamma_n(), wt = gamma_t();
    for (int c = 0; c < 3; ++c) p[c] = p1[c] + wn * dn * fr.n[c] + wt * (d[c] - dn * fr.n[c]);
  }
  bool use_blend(const RingFrame& fr) const {
    if (fr.npg <= 0) return false;
    const int g = pg_class(fr);
    return pcost[g][1] < pcost[g][0];
  }
  // Snap (header flag, the encoder's per-mesh choice; for CAD meshes, whose axis-aligned and grid-like faces repeat
  // coordinates, as the single-rate coder's Snap in prediction.cpp): each world coordinate of the prediction moves
  // to the nearest ring vertex's coordinate on that axis when one lies within kSnapReach x the ring scale; gated
  // per class of the normal's alignment with a world axis (|n_max| >= 0.999, >= 0.95, below) by decayed costs
  // sum log2(1 + |q - round(p)|) with and without the snap, both sides.
  bool snap_on = false;
  double scost[3][2] = {};
  static constexpr double kSnapReach = 1.0;
  static int snap_class(const RingFrame& fr) {
    const double a = std::max({std::fabs(fr.n[0]), std::fabs(fr.n[1]), std::fabs(fr.n[2])});
    return a >= 0.999 ? 0 : a >= 0.95 ? 1 : 2;
  }
  static void snap(const RingFrame& fr, double p[3]) {
    for (int c = 0; c < 3; ++c) {
      double best = kSnapReach * fr.scale;
      double to = p[c];
      for (std::uint32_t i = 0; i < fr.nrc; ++i) {
        const double d = std::fabs(fr.rc[c][i] - p[c]);
        if (d < best) best = d, to = fr.rc[c][i];
      }
      p[c] = to;
    }
  }
  // The residual frame's normal: the ring normal, or with the snap its nearest world axis (the rotation is then a
  // signed permutation, so the snapped world coordinates stay exact residual zeros).
  const double* frame_normal(const RingFrame& fr, double w[3]) const {
    if (!snap_on) return fr.n;
    int dom = 0;
    for (int c = 1; c < 3; ++c)
      if (std::fabs(fr.n[c]) > std::fabs(fr.n[dom])) dom = c;
    for (int c = 0; c < 3; ++c) w[c] = 0;
    if (fr.n[dom] != 0) w[dom] = fr.n[dom] > 0 ? 1 : -1;
    return w;
  }
  bool use_snap(const RingFrame& fr) const {
    if (!snap_on) return false;
    const int g = snap_class(fr);
    return scost[g][1] < scost[g][0];
  }
  void base_prediction(const RingFrame& fr, double p[3]) const {
    double p1[3];
    ring_fit(fr, p1);
    if (use_blend(fr))
      blend(fr, p1, p);
    else
      for (int c = 0; c < 3; ++c) p[c] = p1[c];
  }
  void predict(const RingFrame& fr, std::int32_t max_code, IVec3& pred) const {
    double p[3];
    base_prediction(fr, p);
    if (use_snap(fr)) snap(fr, p);
    for (int c = 0; c < 3; ++c) pred[c] = round_to_grid(p[c], max_code);
  }
  // After coding q: the fit and the gate.
  void update(const RingFrame& fr, const IVec3& q) {
    if (snap_on) {
      double p[3], ps[3], c0 = 0, c1 = 0;
      base_prediction(fr, p);
      for (int c = 0; c < 3; ++c) ps[c] = p[c];
      snap(fr, ps);
      for (int c = 0; c < 3; ++c) {
        c0 += std::log2(1 + std::fabs(q[c] - std::floor(p[c] + 0.5)));
        c1 += std::log2(1 + std::fabs(q[c] - std::floor(ps[c] + 0.5)));
      }
      const int g = snap_class(fr);
      scost[g][0] = kGateDecay * scost[g][0] + c0;
      scost[g][1] = kGateDecay * scost[g][1] + c1;
    }
    if (fr.npg > 0) {
      double p1[3];
      ring_fit(fr, p1);
      const int g = pg_class(fr);
      double p2[3], cost1 = 0, cost2 = 0;
      blend(fr, p1, p2);
      for (int c = 0; c < 3; ++c) {
        cost1 += std::log2(1 + std::fabs(q[c] - std::floor(p1[c] + 0.5)));
        cost2 += std::log2(1 + std::fabs(q[c] - std::floor(p2[c] + 0.5)));
      }
      pcost[g][0] = kGateDecay * pcost[g][0] + cost1;
      pcost[g][1] = kGateDecay * pcost[g][1] + cost2;
      const double inv = 1.0 / fr.scale;
      double d[3], e[3], dn = 0, en = 0;
      for (int c = 0; c < 3; ++c) {
        d[c] = (fr.pg[c] - p1[c]) * inv, e[c] = (q[c] - p1[c]) * inv;
        dn += d[c] * fr.n[c], en += e[c] * fr.n[c];
      }
      gn_xy += std::clamp(en * dn, -1.0, 1.0);
      gn_xx += dn * dn;
      double txy = 0, txx = 0;
      for (int c = 0; c < 3; ++c) {
        const double dt = d[c] - dn * fr.n[c], et = e[c] - en * fr.n[c];
        txy += dt * et, txx += dt * dt;
      }
      gt_xy += std::clamp(txy, -1.0, 1.0);
      gt_xx += txx;
    }
    const double inv = 1.0 / fr.scale;
    double e[3], en = 0;
    for (int c = 0; c < 3; ++c) e[c] = (q[c] - fr.c[c]) * inv, en += e[c] * fr.n[c];
    double txy = 0, txx = 0;
    for (int c = 0; c < 3; ++c) {
      const double f = fr.t[c] * inv;
      txy += (e[c] - en * fr.n[c]) * f;
      txx += f * f;
    }
    st_xy += std::clamp(txy, -4.0, 4.0);
    st_xx += txx;
    const double hf = fr.h * inv;
    const int g = h_class(fr);
    cost_on[g] = kGateDecay * cost_on[g] + std::log2(1 + std::fabs(en - beta() * hf) * fr.scale);
    cost_off[g] = kGateDecay * cost_off[g] + std::log2(1 + std::fabs(en) * fr.scale);
    sn_xy += std::clamp(en, -1.0, 1.0) * hf;
    sn_xx += hf * hf;
  }
};

// Coarse precision (issue 7 part B): the vertices a LOD adds are coded on the grid of p <= Q bits (the LOD
// table's precision), as codes c = q >> s, s = Q - p; the decoder places such a vertex at the centre of its cell
// of the Q grid, cell_centre(c, s), and encoder and decoder predict from those values. When p rises from one
// LOD to the next, the batch opens with a refinement record (encode_refinement) that gives every vertex already
// decoded the missing bits of its codes, so the last LOD (p = Q) is exact.
inline std::int32_t cell_centre(std::int32_t c, int shift) {
  return shift > 0 ? static_cast<std::int32_t>((static_cast<std::uint32_t>(c) << shift) + (1u << (shift - 1))) : c;
}
// The quantizer whose codes are the Q-bit codes shifted right by Q - bits (same origin, step x 2^(Q - bits)):
// the base mesh goes through the Edgebreaker codec on it.
inline Quantizer coarse_quantizer(const Quantizer& quant, int bits) {
  if (bits >= quant.bits) return quant;
  Quantizer c = quant;
  c.bits = bits;
  c.side = static_cast<float>(quant.step() * static_cast<double>(1u << (quant.bits - bits)) *
                              static_cast<double>((1u << bits) - 1u));
  return c;
}

// A new vertex's position against its ring frame: the residual to the prediction, rotated into the ring frame,
// on the grid of `shift` (0: the full grid). Returns the position the decoder places it at (the cell centre).
inline IVec3 encode_ring_position(PositionModels& pm, entropy::RangeEncoder& enc, const RingFrame& fr, int ctx,
                                  const IVec3& q, std::int32_t max_code, int shift = 0) {
  IVec3 pred;
  pm.predict(fr, max_code, pred);
  double wn[3];
  const LiftRotation rot(pm.frame_normal(fr, wn));
  IVec3 placed;
  std::int64_t r[3];
  for (int c = 0; c < 3; ++c) {
    r[c] = (q[c] >> shift) - (pred[c] >> shift);
    placed[c] = cell_centre(q[c] >> shift, shift);
  }
  const auto s = rot.forward(r[0], r[1], r[2]);
  for (int j = 0; j < 3; ++j) pm.res[j == 0 ? 0 : 1][ctx].encode(enc, static_cast<std::int32_t>(s[j]));
  pm.update(fr, placed);
  return placed;
}
// Decodes what encode_ring_position wrote into q (the cell centre); false (with `bad` the offending code) when a
// coordinate leaves the grid [0, max_code >> shift].
inline bool decode_ring_position(PositionModels& pm, entropy::RangeDecoder& dec, const RingFrame& fr, int ctx,
                                 std::int32_t max_code, IVec3& q, std::int64_t& bad, int shift = 0) {
  IVec3 pred;
  pm.predict(fr, max_code, pred);
  double wn[3];
  const LiftRotation rot(pm.frame_normal(fr, wn));
  std::int64_t s[3];
  for (int j = 0; j < 3; ++j) s[j] = pm.res[j == 0 ? 0 : 1][ctx].decode(dec);
  const auto d = rot.inverse(s[0], s[1], s[2]);
  for (int c = 0; c < 3; ++c) {
    const std::int64_t x = static_cast<std::int64_t>(pred[c] >> shift) + d[c];
    if (x < 0 || x > (max_code >> shift)) {
      bad = x;
      return false;
    }
    q[c] = cell_centre(static_cast<std::int32_t>(x), shift);
  }
  pm.update(fr, q);
  return true;
}

// The encoders' per-mesh snap choice (ProgressiveOptions::snap = -1): in the first of the two coding passes every
// new vertex's position is also coded into two side streams, without and with the snap; the pass that is written
// uses the snap if it measured at least 1 % smaller.
struct SnapTrial {
  bool active = false;
  PositionModels off, on;
  std::string off_bytes, on_bytes;
  entropy::RangeEncoder off_enc{off_bytes}, on_enc{on_bytes};
  SnapTrial() { on.snap_on = true; }
  void code(const RingFrame& fr, int ctx, const IVec3& q, std::int32_t max_code, int shift) {
    if (!active) return;
    encode_ring_position(off, off_enc, fr, ctx, q, max_code, shift);
    encode_ring_position(on, on_enc, fr, ctx, q, max_code, shift);
  }
  bool snap_wins() {
    off_enc.finish();
    on_enc.finish();
    return on_bytes.size() * 100 < off_bytes.size() * 99;  // a 1 % margin: the written pass is on coarser grids
  }
};

// Refinement record (precision rising from shift `from` to `to` < from): for every vertex in id order, x, y, z,
// the code bits from from - 1 down to `to`, each one adaptive bit. Context: the bit's rank (0, 1, 2+) and where
// the mean of the vertex's face neighbours (current positions, as the decoder has them at that point) lies
// against the two halves the bit chooses between: clearly in the lower / near the middle below / near the middle
// above / clearly in the upper half; a vertex without faces has a context of its own. Measured: about 1.0 bit
// per refinement bit on the bunny (the bits refined lie below the neighbours' prediction noise); the context
// still saves 0.03-0.4 % of the stream against the rank alone (bunny 89713 -> 89684 B, mannequin-devil
// 33955 -> 33827 B). The coarse residuals at birth save about as much as the refinements cost.
struct RefineModels {
  entropy::BitModel bit[3][5];
  entropy::BitModel vote[5][3][5];  // [refine_vote - 1][rank][refine_context]
};
// Refinement vote: the face neighbours already refined in this record (lower ids, their codes at shift `to`)
// whose code on the axis shares v's prefix above bit b vote for bit b: 0 none, 1 / 2 one / several say 0, 3 / 4
// one / several say 1, 5 mixed; with a vote the bit is coded in vote[class - 1][rank][refine_context]. CAD meshes
// repeat coordinates along their faces, so a sharing neighbour's bit is usually v's (cheese collapse 30340 ->
// 26708 B). Vertices with more than 32 faces get no vote (bounded work).
struct RefineNeighbours {
  std::uint32_t w[64];
  int n = 0;
};
inline void refine_neighbours(const Topo& m, std::uint32_t v, RefineNeighbours& nb) {
  nb.n = 0;
  if (m.vf[v].size() > 32) return;
  for (const std::uint32_t f : m.vf[v])
    for (const std::uint32_t x : m.tri[f]) {
      if (x >= v) continue;
      bool dup = false;
      for (int i = 0; i < nb.n; ++i) dup |= nb.w[i] == x;
      if (!dup && nb.n < 64) nb.w[nb.n++] = x;
    }
}
inline int refine_vote(const Topo& m, const RefineNeighbours& nb, int c, std::int64_t prefix, int b, int to) {
  int n0 = 0, n1 = 0;
  for (int i = 0; i < nb.n; ++i) {
    const std::int64_t code = static_cast<std::int64_t>(m.q[nb.w[i]][c]) >> to;  // refined code
    if ((code >> (b - to + 1)) != prefix) continue;
    if ((code >> (b - to)) & 1) ++n1; else ++n0;
  }
  return n0 + n1 == 0 ? 0 : n1 == 0 ? (n0 == 1 ? 1 : 2) : n0 == 0 ? (n1 == 1 ? 3 : 4) : 5;
}
inline void neighbour_mean(const Topo& m, std::uint32_t v, double mean[3], bool& any) {
  double s[3] = {0, 0, 0};
  std::uint32_t n = 0;
  for (const std::uint32_t f : m.vf[v])
    for (const std::uint32_t x : m.tri[f]) {
      if (x == v) continue;
      for (int c = 0; c < 3; ++c) s[c] += m.q[x][c];
      ++n;
    }
  any = n > 0;
  for (int c = 0; c < 3; ++c) mean[c] = n ? s[c] / n : 0.0;
}
inline int refine_context(bool any, double mean, std::int64_t code_above, int bit_shift) {
  if (!any) return 4;
  // The bit chooses [lo, lo + w) or [lo + w, lo + 2w) with w = 2^bit_shift, lo = code_above << (bit_shift + 1).
  const double w = std::ldexp(1.0, bit_shift);
  const double t = (mean - static_cast<double>(code_above) * 2 * w) / w - 1.0;  // 0 = the middle
  return t < -0.5 ? 0 : t < 0 ? 1 : t < 0.5 ? 2 : 3;
}
// `truth(v)`: the exact Q-grid position of the mirror's vertex v; the mirror's positions become the new centres.
// The same bits also go to `side` (statistics) with `side_models`.
template <class Truth>
inline void encode_refinement(RefineModels& rm, entropy::RangeEncoder& enc, RefineModels& side_models,
                              entropy::RangeEncoder& side, Topo& m, const Truth& truth, int from, int to) {
  RefineNeighbours nb;
  for (std::uint32_t v = 0; v < m.q.size(); ++v) {
    const IVec3 t = truth(v);
    double mean[3];
    bool any = false;
    neighbour_mean(m, v, mean, any);
    refine_neighbours(m, v, nb);
    for (int c = 0; c < 3; ++c) {
      std::int64_t code = t[c] >> from;
      for (int b = from - 1; b >= to; --b) {
        const int bit = (t[c] >> b) & 1;
        const int rank = std::min(from - 1 - b, 2), ctx = refine_context(any, mean[c], code, b);
        const int vote = refine_vote(m, nb, c, code, b, to);
        enc.encode(vote ? rm.vote[vote - 1][rank][ctx] : rm.bit[rank][ctx], bit);
        side.encode(vote ? side_models.vote[vote - 1][rank][ctx] : side_models.bit[rank][ctx], bit);
        code = code << 1 | bit;
      }
      m.q[v][c] = cell_centre(static_cast<std::int32_t>(code), to);
    }
  }
}
inline void decode_refinement(RefineModels& rm, entropy::RangeDecoder& dec, Topo& m, int from, int to) {
  RefineNeighbours nb;
  for (std::uint32_t v = 0; v < m.q.size(); ++v) {
    double mean[3];
    bool any = false;
    neighbour_mean(m, v, mean, any);
    refine_neighbours(m, v, nb);
    for (int c = 0; c < 3; ++c) {
      std::int64_t code = m.q[v][c] >> from;
      for (int b = from - 1; b >= to; --b) {
        const int rank = std::min(from - 1 - b, 2), vote = refine_vote(m, nb, c, code, b, to);
        const int ctx = refine_context(any, mean[c], code, b);
        code = code << 1 | dec.decode(vote ? rm.vote[vote - 1][rank][ctx] : rm.bit[rank][ctx]);
      }
      m.q[v][c] = cell_centre(static_cast<std::int32_t>(code), to);
    }
  }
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

struct Models {
  entropy::WarmBitModel sel[kSplitContexts];  // split bit, by split_context
  entropy::SymbolModel<5, entropy::WarmBitModel> start[12];  // rank of the cut's start in start_order, by min(span, 11)
  entropy::SymbolModel<5, entropy::WarmBitModel> span[kMaxRing + 1];
  PositionModels res;  // ring-position coder
  RefineModels refine;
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

// Ends a batch's range-coded stream `coded` (both methods): minimal flush (RangeEncoder::finish_minimal) and the
// always-zero first byte left out; the decoder reads it with RangeDecoder::kNoLeadByte, padding zeros (the LOD
// table gives the length). False if the first byte was not 0 (cannot happen).
inline bool finish_batch(entropy::RangeEncoder& enc, std::string& coded) {
  enc.finish_minimal();
  if (coded.empty()) return true;
  if (coded[0] != 0) return false;
  coded.erase(0, 1);
  return true;
}

// The end of a batch in both encoders: finish_batch, the decoder's density bound (justified() in
// progressive_decoder.cpp: at most (bytes + 8) x 9400 / 11 records), then the payload appended to `payloads` and its size to
// `batch_bytes`. kInternal if either check fails (neither can for a well-formed encoder).
inline Status close_batch(entropy::RangeEncoder& enc, std::string& payload, std::size_t records,
                          std::uint64_t& batch_bytes, std::vector<std::string>& payloads) {
  if (!finish_batch(enc, payload))
    return make_error(ErrorCode::kInternal, "progressive: range coder's first byte is not 0");
  if (static_cast<std::uint64_t>(records) > (payload.size() + 8) * 9400 / 11)
    return make_error(ErrorCode::kInternal, "progressive: batch denser than the decoder's bound");
  batch_bytes += payload.size();
  payloads.push_back(std::move(payload));
  return {};
}

// progressive_decoder.cpp; the encoder uses them to replay exactly what the decoder will see.
Result<ProgressiveHeader> parse_header(std::span<const std::uint8_t> bytes, bool verify_checksum);
// CRC-16/CCITT of bytes 0 .. kHeaderCrcAt-1 followed by kFixedHeader .. header_end-1.
std::uint16_t header_crc(std::span<const std::uint8_t> bytes, std::size_t header_end);
// Reads the size and counts of the LOD records after h.known_lods that `bytes` holds (kCorrupt when inconsistent;
// OK and fewer known LODs when the bytes end first). A complete walk ends exactly at h.stream_bytes.
Status walk_lods(std::span<const std::uint8_t> bytes, ProgressiveHeader& h);
// The checksum of a complete LOD record l (kCorrupt on a mismatch).
Status check_lod(std::span<const std::uint8_t> bytes, const LodInfo& l, int index);
// The base mesh on the grid of `bits` <= quant.bits (cell centres of the Q grid in `out`).
Status decode_base(std::span<const std::uint8_t> payload, const Quantizer& quant, std::uint32_t nv, std::uint32_t nf,
                   Topo& out, int bits);

// progressive_encoder.cpp: writes the fixed header (method in byte 17), the LOD table (fills the offsets of
// `lods` and replaces their Hausdorff values by the stored, coded ones) and the payloads, each opened by its
// CRC-32; both methods.
Result<std::string> assemble_stream(std::uint32_t nv, std::uint32_t nf, const Quantizer& quant, float diagonal,
                                    ProgressiveMethod method, bool snap, std::vector<LodInfo>& lods,
                                    const std::vector<std::string>& payloads, std::size_t& header_end);

// Step (1) of both encoders: the input's triangles over its positions on the quantization grid.
Topo quantized_topo(const Mesh& mesh, const Quantizer& quant);

// Without a measure, a LOD's Hausdorff distance is estimated as this fraction of its mean edge length (bunny:
// 0.3 at the base).
constexpr double kEdgeToHausdorff = 0.25;

// Mean edge length (model units, over the faces' three edges) of the faces `use` accepts, positions `at(v)`.
template <class Use, class At>
double mean_edge(const Topo& m, const Quantizer& quant, const Use& use, const At& at) {
  double sum = 0;
  std::size_t n = 0;
  for (std::size_t f = 0; f < m.tri.size(); ++f) {
    if (!use(f)) continue;
    const auto& t = m.tri[f];
    for (int j = 0; j < 3; ++j) {
      const IVec3 a = at(t[j]), b = at(t[(j + 1) % 3]);
      double d2 = 0;
      for (int c = 0; c < 3; ++c) d2 += static_cast<double>(a[c] - b[c]) * static_cast<double>(a[c] - b[c]);
      sum += std::sqrt(d2);
      ++n;
    }
  }
  return n ? sum / static_cast<double>(n) * quant.step() : 0.0;
}

// The encoders' choice of a LOD's precision: the smallest bits whose grid step is at most `target_step`
// (model units), at least `floor_bits`, at most quant.bits.
inline int precision_for(const Quantizer& quant, double target_step, int floor_bits) {
  int bits = quant.bits;
  const double step = quant.step();
  if (step > 0 && target_step > 0)
    while (bits > 1 && step * std::ldexp(1.0, quant.bits - bits + 1) <= target_step) --bits;
  return std::clamp(std::max(bits, floor_bits), 1, quant.bits);
}

// The two-pass rule: per LOD of a full-precision pass (Hausdorff distances measured), the smallest precision whose
// half step is at most frac x the distance, never below the previous LOD's; the last LOD at quant.bits.
// LODs of at most small_share x the full mesh's vertices use frac_small instead (when > 0): their vertices are few,
// so the bits a coarser grid saves at birth come back later as refinement bits on few vertices, while the
// prefixes that end there are the cheapest. first_bits > 0: LOD 0's precision (chosen otherwise), the rule after.
inline std::vector<int> precision_plan(const Quantizer& quant, const std::vector<LodInfo>& lods, double frac,
                                       double frac_small = 0, double small_share = 0, int first_bits = 0) {
  std::vector<int> plan;
  int prev = 1;
  const double small_vertices = lods.empty() ? 0.0 : small_share * static_cast<double>(lods.back().vertices);
  for (std::size_t k = 0; k < lods.size(); ++k) {
    const double f = frac_small > 0 && static_cast<double>(lods[k].vertices) <= small_vertices ? frac_small : frac;
    prev = k + 1 == lods.size()        ? quant.bits
           : k == 0 && first_bits > 0 ? std::clamp(first_bits, 1, quant.bits)
                                      : precision_for(quant, 2 * f * lods[k].hausdorff, prev);
    plan.push_back(prev);
  }
  return plan;
}

// Both encoders' coding passes under that rule: `code_pass(plan, samples)` codes every LOD (an empty plan: all at
// full precision, or the mean-edge estimate when samples == 0) and fills `lods`; with a measure, a first pass at
// full precision (at most 1000 samples per direction) gives the distances the plan is made from.
template <class Pass>
Status code_with_precision_plan(Pass&& code_pass, const std::vector<LodInfo>& lods, const Quantizer& quant,
                                const ProgressiveOptions& options, std::uint64_t samples, std::size_t batches) {
  std::vector<int> plan;
  const double frac = options.coarse_step_fraction;
  if (frac > 0 && samples > 0 && batches > 0) {
    TESSERA_TRY(code_pass(std::vector<int>(batches + 1, quant.bits), std::min<std::uint64_t>(samples, 1000)));
    plan = precision_plan(quant, lods, frac, options.coarse_small_fraction, options.small_lod_share);
  }
  return code_pass(plan, samples);
}

// Step (5) of both encoders: the LOD table, each LOD measured against the full mesh `reference` with the metric
// module (`samples` per direction, exact, one thread; no measure when samples == 0 or the reference is empty);
// the reference's BVH is built once, at the first measure.
class LodMeter {
 public:
  LodMeter(const Mesh& reference, const Quantizer& quant, int samples)
      : reference_(reference), quant_(quant), measure_(samples > 0 && reference.num_faces() > 0), samples_(samples) {}
  // Appends t's counts, its precision `bits` and, when `measured`, its Hausdorff distance to the reference
  // (else 0).
  Status add(const Topo& t, bool measured, int bits);
  std::vector<LodInfo>& lods() { return lods_; }
  double seconds() const { return seconds_; }

 private:
  const Mesh& reference_;
  const Quantizer& quant_;
  bool measure_;
  int samples_;
  bool have_tree_ = false;
  metric::TriangleBvh reference_tree_;  // built at the first measure, reused by every LOD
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
                                std::span<const std::uint8_t> alive_faces, const Quantizer& quant, int bits);


// The start of both encoders' coding passes: the base mesh's precision (plan[0]; without a plan, with coarse
// levels on (frac > 0) and batches to follow, from the base's mean edge length at exact positions; else
// quant.bits), then encode_base at that precision. Sets `base_bits`.
inline Result<EncodedBase> encode_pass_base(const Topo& work, std::span<const IVec3> q_in,
                                            std::span<const std::uint8_t> dead, std::span<const std::uint8_t> alive,
                                            const Quantizer& quant, const std::vector<int>& plan, double frac,
                                            bool has_batches, int& base_bits) {
  base_bits = quant.bits;
  if (!plan.empty()) {
    base_bits = plan[0];
  } else if (frac > 0 && has_batches) {
    const double edge = mean_edge(work, quant, [&](std::size_t f) { return alive[f] != 0; },
                                  [&](std::uint32_t v) { return q_in[v]; });
    base_bits = precision_for(quant, 2 * frac * kEdgeToHausdorff * edge, 1);
  }
  return encode_base(work, q_in, dead, alive, quant, base_bits);
}

// A batch's precision in both encoders: plan[lod] when there is a plan; else, when `estimate` (coarse levels on,
// not the last batch), from the previous LOD's mean edge (replica `mirror`, exact positions q_in[dec2in[v]])
// scaled by sqrt(vertices before / after adding `added`), never below prev_bits; else quant.bits.
inline int batch_precision(const std::vector<int>& plan, std::size_t lod, bool estimate, const Topo& mirror,
                           const Quantizer& quant, std::span<const IVec3> q_in, std::span<const std::uint32_t> dec2in,
                           std::size_t added, double frac, int prev_bits) {
  if (!plan.empty()) return plan[lod];
  if (!estimate) return quant.bits;
  const auto n = static_cast<double>(mirror.q.size());
  const double edge = mean_edge(mirror, quant, [](std::size_t) { return true; },
                                [&](std::uint32_t v) { return q_in[dec2in[v]]; }) *
                      std::sqrt(n / (n + static_cast<double>(added)));
  return precision_for(quant, 2 * frac * kEdgeToHausdorff * edge, prev_bits);
}

}  // namespace tessera::codec::prog
