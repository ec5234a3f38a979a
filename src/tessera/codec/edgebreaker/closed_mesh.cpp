// Cutting a triangle soup into oriented manifold pieces and closing their holes.
//
// Edges are grouped by their unordered vertex pair (a counting sort on the smaller endpoint, then, inside each
// bucket, a grouping on the other endpoint through two per-vertex slots); a pair of opposite half-edges is glued, anything else is cut. This is the
// "cutting" step of Gueziec, Taubin, Lazarus & Horn, "Converting sets of polygons to manifold surfaces by
// cutting and stitching" (1998), without their stitching: the stitch information is kept as a glue map by the
// codec instead. Vertex fans are walked through the twins (corner c is joined to the corner on the far side of
// its incoming edge, a one-to-one relation, so every fan is a chain or a cycle of corners). Holes are closed by
// a dummy vertex per boundary loop, as in Rossignac's Edgebreaker and Draco's encoder, so that the connectivity
// coder only ever sees closed manifolds.
#include "tessera/codec/edgebreaker/closed_mesh.h"

#include <algorithm>
#include <cassert>
#include <memory>

namespace tessera::codec::eb {

ClosedMesh build_closed_mesh(const Mesh& mesh) {
  ClosedMesh out;
  const std::uint32_t nv0 = static_cast<std::uint32_t>(mesh.num_vertices());
  const std::uint32_t nf0 = static_cast<std::uint32_t>(mesh.num_faces());
  std::vector<std::uint32_t> cv;
  cv.reserve(3ull * nf0);
  std::vector<std::uint8_t> used(nv0, 0);
  for (std::uint32_t f = 0; f < nf0; ++f) {
    const auto t = mesh.triangle(FaceId(f));
    const std::uint32_t a = t[0].value, b = t[1].value, c = t[2].value;
    if (a == b || b == c || c == a) {
      out.degenerate.push_back({a, b, c});
      continue;
    }
    cv.push_back(a);
    cv.push_back(b);
    cv.push_back(c);
    used[a] = used[b] = used[c] = 1;
  }
  for (std::uint32_t v = 0; v < nv0; ++v)
    if (!used[v]) out.isolated.push_back(v);
  const std::uint32_t nc = static_cast<std::uint32_t>(cv.size());
  out.num_real_faces = nc / 3;

  // --- twins: bucket half-edges by smaller endpoint, group each bucket by the larger one ---
  // Each entry is (larger endpoint << 32 | corner), corners ascending within a bucket.
  std::vector<std::uint32_t> start(nv0 + 1, 0);
  for (std::uint32_t c = 0; c < nc; ++c) ++start[std::min(cv[c], cv[next_corner(c)]) + 1];
  for (std::uint32_t v = 0; v < nv0; ++v) start[v + 1] += start[v];
  // up[i]: whether entry i's half-edge runs from the smaller endpoint up (two entries of a group are opposite iff
  // their bits differ: no random read of the corners' vertices when gluing).
  const auto order_buf = std::make_unique_for_overwrite<std::uint64_t[]>(nc);  // every entry is written below
  const auto up_buf = std::make_unique_for_overwrite<std::uint8_t[]>(nc);
  std::uint64_t* const order = order_buf.get();
  std::uint8_t* const up = up_buf.get();
  {
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (std::uint32_t f = 0; f < nc; f += 3)
      for (std::uint32_t k = 0; k < 3; ++k) {
        const std::uint32_t c = f + k, a = cv[c], b = cv[k == 2 ? f : c + 1];
        const std::uint32_t i = fill[std::min(a, b)]++;
        order[i] = static_cast<std::uint64_t>(std::max(a, b)) << 32 | c;
        up[i] = a < b;
      }
  }
  // Room for the dummy faces of up to nc boundary half-edges, so that closing the holes does not move (copy and
  // fault in) the whole array again; the unused tail is address space only.
  std::vector<std::uint32_t> twin;
  twin.reserve(4ull * nc);
  twin.assign(nc, kNone);
  std::uint32_t glued = 0;
  {
    // Group each bucket by the larger endpoint without sorting: first[u] / second[u] hold the first two entries
    // naming u in the current bucket (kMany from a third on), reset after the bucket.
    constexpr std::uint32_t kMany = kNone - 1;
    std::vector<std::uint32_t> first(nv0, kNone), second(nv0, kNone);
    for (std::uint32_t v = 0; v < nv0; ++v) {
      const std::uint32_t b = start[v], e = start[v + 1];
      for (std::uint32_t i = b; i < e; ++i) {
        const std::uint32_t u = static_cast<std::uint32_t>(order[i] >> 32);
        if (first[u] == kNone)
          first[u] = i;
        else
          second[u] = second[u] == kNone ? i : kMany;
      }
      for (std::uint32_t i = b; i < e; ++i) {
        const std::uint32_t u = static_cast<std::uint32_t>(order[i] >> 32);
        if (first[u] == kNone) continue;  // group already handled
        const std::uint32_t s2 = second[u];
        if (s2 != kNone && s2 != kMany) {
          if (up[first[u]] != up[s2]) {
            const std::uint32_t c0 = static_cast<std::uint32_t>(order[first[u]]), c1 = static_cast<std::uint32_t>(order[s2]);
            twin[c0] = c1;
            twin[c1] = c0;
            glued += 2;
          }
        }
        first[u] = second[u] = kNone;
      }
    }
  }

  // --- vertex fans: corner c is joined to the corner at the same vertex across its incoming edge,
  // twin(prev(c)), and that relation is one-to-one (its inverse is next(twin(c))), so each fan is a chain or a
  // cycle of corners, walked both ways from its smallest corner. In ascending corner order the first corner of
  // an unassigned fan is its smallest: split vertex ids in order of their first corner.
  const std::uint32_t nb = nc - glued;  // boundary half-edges: one dummy face each
  out.corner_vertex.reserve(nc + 3ull * nb);
  out.corner_vertex.assign(nc, kNone);
  {
    std::uint32_t* const vout = out.corner_vertex.data();
    for (std::uint32_t c = 0; c < nc; ++c) {
      if (vout[c] != kNone) continue;
      const std::uint32_t id = static_cast<std::uint32_t>(out.original.size());
      out.original.push_back(cv[c]);
      vout[c] = id;
      for (std::uint32_t x = twin[prev_corner(c)]; x != kNone && vout[x] == kNone; x = twin[prev_corner(x)])
        vout[x] = id;
      for (std::uint32_t t = twin[c]; t != kNone;) {
        const std::uint32_t x = next_corner(t);
        if (vout[x] != kNone) break;
        vout[x] = id;
        t = twin[x];
      }
    }
  }
  out.num_split = static_cast<std::uint32_t>(out.original.size());

  // --- close every boundary loop with a dummy-vertex fan ---
  std::vector<std::uint32_t> bout(out.num_split, kNone);
  for (std::uint32_t c = 0; c < nc; ++c) {
    if (twin[c] != kNone) continue;
    assert(bout[out.corner_vertex[c]] == kNone);
    bout[out.corner_vertex[c]] = c;
  }
  twin.resize(nc + 3ull * nb, kNone);
  std::uint32_t vid = out.num_split;
  std::vector<std::uint32_t> loop;
  for (std::uint32_t c0 = 0; c0 < nc; ++c0) {
    if (twin[c0] != kNone) continue;
    // Trace the loop that starts with boundary half-edge c0.
    loop.clear();
    std::uint32_t h = c0;
    do {
      loop.push_back(h);
      h = bout[out.corner_vertex[next_corner(h)]];
      assert(h != kNone);
    } while (h != c0);
    const std::uint32_t d = vid++;
    const std::uint32_t base0 = static_cast<std::uint32_t>(out.corner_vertex.size());
    const std::uint32_t n = static_cast<std::uint32_t>(loop.size());
    for (std::uint32_t i = 0; i < n; ++i) {
      const std::uint32_t hh = loop[i];
      const std::uint32_t a = out.corner_vertex[hh], b = out.corner_vertex[next_corner(hh)];
      const std::uint32_t base = base0 + 3 * i;
      out.corner_vertex.push_back(b);  // base+0: b->a, twin of hh
      out.corner_vertex.push_back(a);  // base+1: a->d
      out.corner_vertex.push_back(d);  // base+2: d->b
      twin[hh] = base;
      twin[base] = hh;
      const std::uint32_t nbase = base0 + 3 * ((i + 1) % n);  // face of the next boundary edge b->c: b->d at +1
      twin[base + 2] = nbase + 1;
      twin[nbase + 1] = base + 2;
    }
  }
  out.num_vertices = vid;
  out.twin = std::move(twin);
  return out;
}

}  // namespace tessera::codec::eb
