// Topological surgery, the gluing step: from the vertex tree and jump edges back to the cut polygon ("bounding
// loop"), and from the triangle tree back to the polygon's triangulation.
//
// Taubin & Rossignac (1998), section 4: the decoder walks around the vertex spanning tree to obtain the bounding
// loop, a polygon with one corner per side of every cut edge, whose corners map to mesh vertices; the triangle
// tree then triangulates that polygon, each run marching left or right along it and each branching triangle
// splitting it at the corner fixed by the size of its first subtree. Here the walk is over the ribbon graph of
// cut edges (tree edges plus jump edges, in their cyclic order around each vertex): arriving at a vertex by its
// slot i it leaves by slot i+1, which is the boundary of the cut disk traversed once. Triangle (a, m, b) over the
// polygon interval [a, b]: leaf m = a+1 = b-1; left-only m = b-1; right-only m = a+1; branching
// m = a + 1 + (triangles in the left subtree). Both functions are O(size) and reject inconsistent symbols
// (a walk that closes early, slots out of range, sizes that do not fit the interval) with kCorrupt.
#include <algorithm>

#include <fmt/format.h>

#include "tessera/codec/surgery/surgery_parts.h"

namespace tessera::codec::surgery {
namespace {
Error corrupt(std::string what) { return make_error(ErrorCode::kCorrupt, "connectivity section: " + what); }
}  // namespace

Result<std::vector<std::uint32_t>> bounding_loop(std::span<const std::uint32_t> child_count,
                                                 std::span<const Jump> jumps) {
  const std::uint32_t nv = static_cast<std::uint32_t>(child_count.size());
  const std::uint32_t nj = static_cast<std::uint32_t>(jumps.size());
  if (nv == 0) return corrupt("empty vertex tree");
  // Edge ids: tree edge to child w is w (1..nv-1), jump j is nv + j. End 0 is at the parent / at a, end 1 at
  // the child / at b. Base stub list of v: parent end, then the child ends in preorder.
  std::vector<std::uint32_t> deg(nv, 0);
  for (std::uint32_t v = 0; v < nv; ++v) deg[v] = (v ? 1u : 0u) + child_count[v];
  for (const Jump& j : jumps) {
    if (j.a >= nv || j.b >= nv) return corrupt("jump edge end out of range");
    ++deg[j.a];
    ++deg[j.b];
  }
  std::vector<std::uint32_t> begin(nv + 1, 0);
  for (std::uint32_t v = 0; v < nv; ++v) begin[v + 1] = begin[v] + deg[v];
  const std::uint32_t nstubs = begin[nv];
  if (nstubs != 2 * (nv - 1 + nj)) return corrupt("vertex tree child counts do not add up");
  std::vector<std::uint32_t> end_at(nstubs, kNone);  // stub -> edge end id (2 * edge + end)
  // Jump ends first, at their slots.
  for (std::uint32_t k = 0; k < nj; ++k) {
    const Jump& j = jumps[k];
    for (int e = 0; e < 2; ++e) {
      const std::uint32_t v = e ? j.b : j.a, slot = e ? j.slot_b : j.slot_a;
      if (slot >= deg[v]) return corrupt("jump edge slot out of range");
      std::uint32_t& x = end_at[begin[v] + slot];
      if (x != kNone) return corrupt("two jump edges in one slot");
      x = 2 * (nv + k) + static_cast<std::uint32_t>(e);
    }
  }
  // Tree ends fill the remaining slots in order: parent end first, then children (preorder parse).
  std::vector<std::uint32_t> fill(begin.begin(), begin.end() - 1);
  auto place = [&](std::uint32_t v, std::uint32_t id) -> bool {
    while (fill[v] < begin[v + 1] && end_at[fill[v]] != kNone) ++fill[v];
    if (fill[v] >= begin[v + 1]) return false;
    end_at[fill[v]++] = id;
    return true;
  };
  {
    std::vector<std::pair<std::uint32_t, std::uint32_t>> st;  // (vertex, children left)
    st.emplace_back(0u, child_count[0]);
    for (std::uint32_t w = 1; w < nv; ++w) {
      while (!st.empty() && st.back().second == 0) st.pop_back();
      if (st.empty()) return corrupt("vertex tree has more than one root");
      const std::uint32_t p = st.back().first;
      --st.back().second;
      if (!place(p, 2 * w) || !place(w, 2 * w + 1)) return corrupt("vertex tree stubs overflow");
      st.emplace_back(w, child_count[w]);
    }
  }
  std::vector<std::uint32_t> stub_of_end(2 * (nv + nj), kNone), owner(nstubs, 0);
  for (std::uint32_t v = 0; v < nv; ++v)
    for (std::uint32_t i = begin[v]; i < begin[v + 1]; ++i) {
      if (end_at[i] == kNone) return corrupt("empty cut-edge slot");
      stub_of_end[end_at[i]] = i;
      owner[i] = v;
    }
  // Walk: leave the root by its slot 0.
  std::vector<std::uint32_t> loop;
  loop.reserve(nstubs);
  if (nstubs == 0) return corrupt("piece without cut edges");
  const std::uint32_t g0 = begin[0];
  std::uint32_t g = g0;
  for (std::uint32_t step = 0; step < nstubs; ++step) {
    const std::uint32_t t = stub_of_end[end_at[g] ^ 1u];
    if (t == kNone) return corrupt("cut edge with one end");
    const std::uint32_t w = owner[t];
    loop.push_back(w);
    g = begin[w] + (t - begin[w] + 1) % deg[w];
    if (g == g0 && step + 1 != nstubs) return corrupt("cut is not a disk (walk closes early)");
  }
  if (g != g0) return corrupt("walk around the cut does not close");
  return loop;
}

Result<std::vector<std::array<std::uint32_t, 3>>> triangulate(std::span<const std::uint8_t> kinds, std::uint32_t n) {
  if (n < 3 || kinds.size() != static_cast<std::size_t>(n) - 2) return corrupt("triangle tree size does not fit the polygon");
  const std::size_t nt = kinds.size();
  // Left-subtree sizes of the branching nodes: reverse preorder with a stack of subtree sizes.
  std::vector<std::uint32_t> lsize(nt, 0), st;
  for (std::size_t i = nt; i-- > 0;) {
    const std::uint8_t k = kinds[i];
    std::uint32_t sz = 1;
    if (k == kLeft || k == kRight) {
      if (st.empty()) return corrupt("triangle tree: run without a continuation");
      sz += st.back();
      st.pop_back();
    } else if (k == kBranch) {
      if (st.size() < 2) return corrupt("triangle tree: branch without two subtrees");
      lsize[i] = st.back();
      sz += st.back();
      st.pop_back();
      sz += st.back();
      st.pop_back();
    } else if (k != kLeaf) {
      return corrupt("triangle tree: bad node kind");
    }
    st.push_back(sz);
  }
  if (st.size() != 1) return corrupt("triangle tree is a forest");
  std::vector<std::array<std::uint32_t, 3>> tris;
  tris.reserve(nt);
  std::vector<std::pair<std::uint32_t, std::uint32_t>> iv{{0u, n - 1}};
  for (std::size_t i = 0; i < nt; ++i) {
    if (iv.empty()) return corrupt("triangle tree overruns the polygon");
    const auto [a, b] = iv.back();
    iv.pop_back();
    const std::uint32_t len = b - a;
    std::uint32_t m = 0;
    switch (kinds[i]) {
      case kLeaf:
        if (len != 2) return corrupt("triangle tree leaf on a wide interval");
        m = a + 1;
        break;
      case kLeft:
        if (len < 3) return corrupt("triangle tree run leaves the polygon");
        m = b - 1;
        iv.emplace_back(a, m);
        break;
      case kRight:
        if (len < 3) return corrupt("triangle tree run leaves the polygon");
        m = a + 1;
        iv.emplace_back(m, b);
        break;
      default:
        if (lsize[i] + 3 > len) return corrupt("triangle tree branch does not fit");
        m = a + 1 + lsize[i];
        iv.emplace_back(m, b);
        iv.emplace_back(a, m);
        break;
    }
    tris.push_back({a, m, b});
  }
  if (!iv.empty()) return corrupt("triangle tree leaves part of the polygon");
  return tris;
}

}  // namespace tessera::codec::surgery
