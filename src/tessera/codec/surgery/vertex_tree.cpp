// Topological surgery, the cutting step: vertex spanning tree, triangle tree and jump edges of each closed piece.
//
// Follows Taubin & Rossignac, "Geometric compression through topological surgery" (ACM TOG 17(2), 1998): a vertex
// spanning tree (VST) is chosen and the surface is cut along its edges; on a genus-0 piece the cut surface is a
// simply connected polygon whose dual graph is the triangle spanning tree, decomposed into runs (generalized
// strips) that branch where a triangle has no edge on the polygon boundary. The VST is grown like the paper's
// "orange peeling": a depth-first walk that at every vertex takes the first unvisited neighbour after the edge
// it came in by, in the cyclic order around the vertex, so the tree spirals around the root hugging the part
// already cut and has few, long runs. Departures: on a genus-g piece the non-tree edges that a breadth-first
// triangle tree leaves uncrossed (exactly 2g of them) are added to the cut as "jump edges" recorded by their two
// ends (vertex, slot among the cut edges around it), which makes the cut surface a disk for any genus (the
// paper instead stores the VST's loops); boundaries are closed beforehand by a dummy vertex per loop
// (closed_mesh.h), so every piece here is closed. The cut polygon's corners (sectors between consecutive cut
// edges around a vertex) are numbered along the walk that bounding_loop.cpp repeats on the decoder side, and
// the triangle tree is listed in preorder from the polygon edge (n-1, 0).
#include <cassert>
#include <unordered_map>

#include <fmt/format.h>

#include "tessera/codec/surgery/surgery_parts.h"

namespace tessera::codec::surgery {

using eb::next_corner;
using eb::prev_corner;

Result<Cut> cut_closed_mesh(const eb::ClosedMesh& cm) {
  const auto& V = cm.corner_vertex;
  const auto& T = cm.twin;
  const std::uint32_t nf = cm.num_faces();
  const std::uint32_t nc = 3 * nf;
  const std::uint32_t nvc = cm.num_vertices;
  auto internal = [](std::string what) { return make_error(ErrorCode::kInternal, "surgery cut: " + what); };
  auto rot = [&](std::uint32_t c) { return next_corner(T[c]); };  // next corner around V[c]

  Cut out;
  std::vector<std::uint8_t> visited(nvc, 0), face_seen(nf, 0), cut(nc, 0), dual(nc, 0);
  std::vector<std::uint32_t> start(nvc, kNone), cur(nvc, kNone), remaining(nvc, 0), local(nvc, kNone);
  std::vector<std::uint32_t> jump_of(nc, kNone), pos(nc, kNone);
  std::vector<std::uint32_t> stack, comp_vertices, comp_faces;

  for (std::uint32_t f0 = 0; f0 < cm.num_real_faces; ++f0) {
    if (face_seen[f0]) continue;
    ComponentSymbols comp;
    comp_vertices.clear();
    comp_faces.clear();
    // --- VST: depth-first, first unvisited neighbour after the entry edge ---
    auto enter = [&](std::uint32_t w, std::uint32_t startc, bool root) -> bool {
      visited[w] = 1;
      local[w] = static_cast<std::uint32_t>(comp_vertices.size());
      comp_vertices.push_back(w);
      comp.child_count.push_back(0);
      std::uint32_t deg = 0, c = startc;
      do {
        c = rot(c);
        if (++deg > nc) return false;
      } while (c != startc);
      start[w] = startc;
      cur[w] = root ? startc : rot(startc);
      remaining[w] = root ? deg : deg - 1;
      stack.push_back(w);
      return true;
    };
    const std::uint32_t root = V[3 * f0];
    if (visited[root]) return internal("piece shares a vertex with an earlier piece");
    if (!enter(root, 3 * f0, true)) return internal("rotation around a vertex does not close");
    while (!stack.empty()) {
      const std::uint32_t v = stack.back();
      if (remaining[v] == 0) {
        stack.pop_back();
        continue;
      }
      const std::uint32_t c = cur[v];
      cur[v] = rot(c);
      --remaining[v];
      const std::uint32_t w = V[next_corner(c)];
      if (visited[w]) continue;
      cut[c] = cut[T[c]] = 1;
      ++comp.child_count[local[v]];
      if (!enter(w, T[c], false)) return internal("rotation around a vertex does not close");
    }
    // --- triangle tree: breadth-first over uncut edges; uncrossed uncut edges become jump edges ---
    face_seen[f0] = 1;
    comp_faces.push_back(f0);
    for (std::size_t i = 0; i < comp_faces.size(); ++i) {
      const std::uint32_t f = comp_faces[i];
      for (std::uint32_t c = 3 * f; c < 3 * f + 3; ++c) {
        if (cut[c]) continue;
        const std::uint32_t g = T[c] / 3;
        if (face_seen[g]) continue;
        face_seen[g] = 1;
        dual[c] = dual[T[c]] = 1;
        comp_faces.push_back(g);
      }
    }
    for (const std::uint32_t f : comp_faces)
      for (std::uint32_t c = 3 * f; c < 3 * f + 3; ++c) {
        if (cut[c] || dual[c] || T[c] < c) continue;
        cut[c] = cut[T[c]] = 1;
        jump_of[c] = jump_of[T[c]] = static_cast<std::uint32_t>(comp.jumps.size());
        comp.jumps.emplace_back();
      }
    const std::uint64_t nverts = comp_vertices.size();
    const std::uint64_t n = 2 * (nverts - 1 + comp.jumps.size());
    if (n < 3 || comp_faces.size() != n - 2)
      return internal(fmt::format("piece with {} vertices, {} faces, {} jump edges is not a closed manifold", nverts,
                                  comp_faces.size(), comp.jumps.size()));
    // --- slots of the jump edges' ends among the cut edges around each vertex ---
    for (const std::uint32_t v : comp_vertices) {
      std::uint32_t slot = 0, c = start[v];
      do {
        if (cut[c]) {
          if (jump_of[c] != kNone) {
            Jump& j = comp.jumps[jump_of[c]];
            if (c < T[c]) {
              j.a = local[v];
              j.slot_a = slot;
            } else {
              j.b = local[v];
              j.slot_b = slot;
            }
          }
          ++slot;
        }
        c = rot(c);
      } while (c != start[v]);
    }
    // --- polygon positions: walk around the cut, leaving the root by its first cut edge ---
    {
      std::uint32_t c = start[root], k = 0;
      std::uint64_t guard = 0;
      do {
        c = next_corner(c);
        for (;;) {
          if (++guard > 3ull * nc + 3) return internal("walk around the cut does not close");
          pos[c] = k;
          if (cut[c]) break;
          c = rot(c);
        }
        ++k;
      } while (c != start[root]);
      if (k != n) return internal(fmt::format("walk around the cut has {} corners, expected {}", k, n));
    }
    // --- triangle tree in preorder from the polygon edge (n-1, 0) ---
    std::unordered_map<std::uint64_t, std::uint32_t> apex;
    apex.reserve(comp_faces.size() * 2);
    for (const std::uint32_t f : comp_faces) {
      const std::uint32_t p[3] = {pos[3 * f], pos[3 * f + 1], pos[3 * f + 2]};
      int r = -1;
      for (int i = 0; i < 3; ++i)
        if (p[i] < p[(i + 1) % 3] && p[(i + 1) % 3] < p[(i + 2) % 3]) r = i;
      if (r < 0) return internal("a triangle is not oriented along the cut polygon");
      apex[static_cast<std::uint64_t>(p[r]) * n + p[(r + 2) % 3]] = p[(r + 1) % 3];
    }
    std::vector<std::pair<std::uint32_t, std::uint32_t>> iv{{0u, static_cast<std::uint32_t>(n - 1)}};
    comp.tri_kind.reserve(comp_faces.size());
    while (!iv.empty()) {
      const auto [a, b] = iv.back();
      iv.pop_back();
      const auto it = apex.find(static_cast<std::uint64_t>(a) * n + b);
      if (it == apex.end()) return internal("cut polygon is not triangulated by the faces");
      const std::uint32_t m = it->second;
      const bool left = m - a > 1, right = b - m > 1;
      comp.tri_kind.push_back(left && right ? kBranch : left ? kLeft : right ? kRight : kLeaf);
      if (right) iv.emplace_back(m, b);
      if (left) iv.emplace_back(a, m);
    }
    if (comp.tri_kind.size() != comp_faces.size()) return internal("triangle tree does not cover the piece");
    out.traversal.insert(out.traversal.end(), comp_vertices.begin(), comp_vertices.end());
    out.components.push_back(std::move(comp));
  }
  return out;
}

}  // namespace tessera::codec::surgery
