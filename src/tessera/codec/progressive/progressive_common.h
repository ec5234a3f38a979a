// Internal to the progressive codec: the dynamic triangle mesh both the encoder's replay and the decoder run,
// the canonical ring of a vertex, the vertex split, and the context models shared bit for bit by encoder and
// decoder. Nothing here is public API.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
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
constexpr std::size_t kFixedHeader = 40;
constexpr std::size_t kLodEntryBytes = 20;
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

// Prediction of the new vertex u: the mean of its ring (all already decoded), rounded.
inline IVec3 predict_new_vertex(const Topo& m, std::uint32_t u, const Ring& ru) {
  std::int64_t s[3] = {0, 0, 0};
  for (std::uint32_t i = 0; i < ru.k; ++i)
    for (int c = 0; c < 3; ++c) s[c] += m.q[ru.v[i]][c];
  IVec3 p;
  const auto k = static_cast<std::int64_t>(ru.k);
  for (int c = 0; c < 3; ++c) p[c] = static_cast<std::int32_t>((2 * s[c] + k) / (2 * k));
  (void)u;
  return p;
}

struct Models {
  entropy::BitModel sel[32];
  entropy::SymbolModel<5> start[kMaxRing + 1];
  entropy::SymbolModel<5> span[kMaxRing + 1];
  entropy::SIntModel<26, 3> res[3][4];  // per axis and per bucket of u's degree
  static int res_ctx(std::uint32_t degree) { return degree <= 4 ? 0 : degree == 5 ? 1 : degree == 6 ? 2 : 3; }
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

}  // namespace tessera::codec::prog
