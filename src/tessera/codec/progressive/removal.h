// Internal to the progressive codec: the vertex-removal method (ProgressiveMethod::kRemoval, docs/progressive.md).
// A batch re-inserts an independent set of vertices removed by the encoder; each re-insertion is "split the
// coarse triangle t that the stream selects into three around the new vertex v, then swap edges opposite v
// until v's star covers its hole" (De Floriani, Magillo & Puppo 1998), coded as one selection bit per coarse
// triangle, the packed swap sequence (one bit per edge of v's growing star, in a canonical first-in first-out
// order) and v's position predicted from its final ring. insert_vertex below is run by the encoder's replay and
// by the decoder, so both see the same meshes, ids and contexts. Nothing here is public API.
#pragma once

#include <chrono>
#include <cmath>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "tessera/codec/progressive/progressive.h"
#include "tessera/codec/progressive/progressive_common.h"

namespace tessera::codec::prog {

constexpr std::uint32_t kRemovalMaxDegree = 8;  // the bound b: only vertices of degree <= b are removed
// Among a pass's candidates (priced below its cost quantile), those of degree < 6 are removed first, then those
// of degree 6, then 7 and 8 (removal_encoder.cpp).
constexpr std::uint32_t kRemovalPreferredDegree = 6;

struct RemovalModels {
  entropy::WarmBitModel select[72];                // selection bit of a coarse triangle, by select_context
  entropy::WarmBitModel swap[kRemovalMaxDegree + 1][3][12];  // swap bit by v's degree, queue position, swap_shape x big
  PositionModels res;                           // ring-position coder, as the collapse method
  RefineModels refine;                          // precision refinements (progressive_common.h)
};

// Context of a coarse triangle's selection bit: its perimeter against the mean perimeter of its edge neighbours
// (a retriangulated hole has longer edges than the surface around it; 4 classes), how many of those
// neighbours an earlier re-insertion of this batch already consumed (0, 1, 2+) and its "open" neighbours: not
// consumed and of higher id, counted as big (0, 1, 2+) and small (0, 1+) by big_faces at the batch's start. A
// selected face is the lowest-id face of its hole and every face of the hole is edge-connected to it, so a hole
// of k >= 4 needs an open neighbour (0 open: only a degree-3 vertex).
// `big` = big_faces of the mesh at the start of the batch.
std::uint32_t select_context(const Topo& m, std::uint32_t f, const std::vector<std::uint32_t>& consumed,
                             std::uint32_t stamp, const std::vector<std::uint8_t>& big);

// out[f] = 1 when face f's perimeter is at least 1.08 times the mean of its edge neighbours' (a hole face is
// larger than the surface around it), else 0; for every face of m (run at the start of a batch).
void big_faces(const Topo& m, std::vector<std::uint8_t>& out);

// The face g != f holding the directed edge q -> p (the neighbour of a face holding p -> q), when exactly one
// face does; kNoVertex otherwise.
std::uint32_t face_across(const Topo& m, std::uint32_t p, std::uint32_t q);

// Shape class of a candidate swap of edge (p, q) to (v, w), v not yet placed (its position is coded after its
// ring): stand-in for v the centroid c of v's current neighbours; the angles at c and at w facing (p, q) sum to
// more than pi when the swap makes the pair Delaunay (Lawson's criterion). 6 classes of that sum S, cut at 2.3,
// 2.8, pi, 3.5 and 4.0 rad, decided from cos S and sin S (products, sums and square roots only, which IEEE
// arithmetic rounds the same everywhere; no libm call on the decoder's path).
inline std::uint32_t swap_shape(const Topo& m, const std::uint32_t* nb, std::uint32_t deg, std::uint32_t p,
                                std::uint32_t q, std::uint32_t w) {
  double c[3] = {0, 0, 0};
  for (std::uint32_t i = 0; i < deg; ++i)
    for (int j = 0; j < 3; ++j) c[j] += m.q[nb[i]][j];
  for (double& x : c) x /= deg;
  // cos and sin of the angle at o between o->a and o->b (0 when a or b coincides with o).
  auto angle = [&](const double* o, std::uint32_t a, std::uint32_t b, double& co, double& si) {
    double u[3], t[3];
    for (int j = 0; j < 3; ++j) u[j] = m.q[a][j] - o[j], t[j] = m.q[b][j] - o[j];
    const double d = u[0] * t[0] + u[1] * t[1] + u[2] * t[2];
    const double x = u[1] * t[2] - u[2] * t[1], y = u[2] * t[0] - u[0] * t[2], z = u[0] * t[1] - u[1] * t[0];
    const double cr = std::sqrt(x * x + y * y + z * z);
    const double len = std::sqrt((u[0] * u[0] + u[1] * u[1] + u[2] * u[2]) * (t[0] * t[0] + t[1] * t[1] + t[2] * t[2]));
    if (!(len > 0)) {
      co = 1, si = 0;
      return;
    }
    co = d / len, si = cr / len;
  };
  const double wo[3] = {static_cast<double>(m.q[w][0]), static_cast<double>(m.q[w][1]), static_cast<double>(m.q[w][2])};
  double ca, sa, cb, sb;
  angle(c, p, q, ca, sa);
  angle(wo, p, q, cb, sb);
  const double cs = ca * cb - sa * sb, ss = sa * cb + ca * sb;  // cos S, sin S; S in [0, 2 pi]
  if (ss >= 0 && cs > -0.99999) {  // S < pi (S = pi exactly falls to the classes above)
    if (cs > -0.6662760212798241) return 0;  // S < 2.3
    if (cs > -0.9422223406686581) return 1;  // S < 2.8
    return 2;
  }
  if (ss >= 0) return 3;                    // S ~ pi
  if (cs < -0.9364566872907963) return 3;   // S < 3.5
  if (cs < -0.6536436208636119) return 4;   // S < 4.0
  return 5;
}

// Re-inserts vertex v (already allocated in q/vf, no faces) into face t: t becomes (v,a,b), faces (v,b,c) and
// (v,c,a) are appended, then the star edges are visited first in, first out; an edge (p, q) opposite v whose
// across face g = (q, p, w) exists, has a higher id than t (t is the lowest-id face of v's hole, so a lower
// face is outside it: no bit), is not consumed, w is not yet a neighbour of v and v has fewer than
// kRemovalMaxDegree neighbours is "swappable": bit(context, g) decides whether it is swapped (faces (v,p,q),
// (q,p,w) -> (v,p,w), (v,w,q)). Every face touched is marked consumed[f] = stamp. Returns false if t is
// degenerate (a repeated vertex); never leaves the mesh invalid (every swap keeps each edge's face count).
// The context passed to bit is swap_shape * 2 + big[g] (big = big_faces at the batch's start).
template <class BitFn>
bool insert_vertex(Topo& m, std::uint32_t t, std::uint32_t v, std::vector<std::uint32_t>& consumed,
                   std::uint32_t stamp, const std::vector<std::uint8_t>& big, BitFn&& bit) {
  const auto tv = m.tri[t];
  const std::uint32_t a = tv[0], b = tv[1], c = tv[2];
  if (a == b || b == c || a == c || a == v || b == v || c == v) return false;
  m.tri[t] = {v, a, b};
  remove_face_from(m.vf[c], t);
  m.vf[v].push_back(t);
  const auto f1 = static_cast<std::uint32_t>(m.tri.size());
  m.add_face(v, b, c);
  m.add_face(v, c, a);
  consumed.resize(m.tri.size(), 0);
  consumed[t] = consumed[f1] = consumed[f1 + 1] = stamp;
  std::uint32_t nb[kRemovalMaxDegree] = {a, b, c};
  std::uint32_t deg = 3;
  // FIFO of star faces whose opposite edge is still open; each swap adds two and closes one, so at most
  // 3 + 2 (b - 3) entries.
  std::uint32_t queue[3 + 2 * kRemovalMaxDegree];
  std::uint32_t head = 0, tail = 0;
  queue[tail++] = t;
  queue[tail++] = f1;
  queue[tail++] = f1 + 1;
  while (head < tail) {
    const std::uint32_t x = queue[head++];
    const std::uint32_t p = m.tri[x][1], q = m.tri[x][2];  // star faces are stored as (v, p, q)
    if (deg >= kRemovalMaxDegree) continue;
    const std::uint32_t g = face_across(m, p, q);
    if (g == kNoVertex || g < t || consumed[g] == stamp) continue;
    const auto& gt = m.tri[g];
    std::uint32_t w = kNoVertex;
    for (int j = 0; j < 3; ++j)
      if (gt[j] == q && gt[(j + 1) % 3] == p) w = gt[(j + 2) % 3];
    if (w == kNoVertex || w == p || w == q || w == v) continue;
    bool known = false;
    for (std::uint32_t i = 0; i < deg; ++i) known |= nb[i] == w;
    if (known) continue;
    const std::uint32_t pending = tail - head;  // open edges still queued after this one
    const std::uint32_t pos_class = pending == 0 ? 0 : pending <= 2 ? 1 : 2;
    if (!bit(deg, pos_class, swap_shape(m, nb, deg, p, q, w) * 2 + (g < big.size() ? big[g] : 0u), g)) continue;
    m.tri[x] = {v, p, w};
    m.tri[g] = {v, w, q};
    remove_face_from(m.vf[p], g);
    remove_face_from(m.vf[q], x);
    m.vf[w].push_back(x);
    m.vf[v].push_back(g);
    consumed[g] = stamp;
    nb[deg++] = w;
    queue[tail++] = x;
    queue[tail++] = g;
  }
  return true;
}

// removal_encoder.cpp: progressive_encode with options.method == kRemoval, called by it once the mesh is
// validated and the grid chosen (`bits`, `quant`); t0 is when the encode started (for the reported seconds).
Result<std::string> removal_encode(const Mesh& mesh, const ProgressiveOptions& options, int bits, const Quantizer& quant,
                                   std::chrono::steady_clock::time_point t0, EncodeStats* stats,
                                   ProgressiveStats* pstats);

// removal_decoder.cpp: one batch of `new_vertices` re-insertions applied to m, the precision of the positions
// going from shift `from` to `to` (a refinement record first when to < from; progressive_common.h).
Status removal_decode_batch(std::span<const std::uint8_t> payload, const Quantizer& quant,
                            std::uint32_t new_vertices, RemovalModels& models, Topo& m, int from, int to);

}  // namespace tessera::codec::prog
