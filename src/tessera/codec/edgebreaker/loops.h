// The explicit boundary loops of an Edgebreaker traversal's conquered region (shared by the default encoder,
// encoder.cpp, and the fast codec's, codec/fast/fast_encoder.cpp): a pool of doubly linked nodes, one per vertex
// occurrence on a loop, each with the half-edge leaving it and its loop's id, plus the loops' sizes.
// Contract: make() reuses released nodes; relabel(start, l) walks the whole loop from `start` (O(loop size)).
// The S and M steps both encoders take are here too: the lockstep walks that find the shorter way round to the
// apex's node w (O(min of the two ways)), the splice of the new triangle (O(1)), and the relabelling of the loops a
// split leaves or a merge joins (O(size of the part relabelled)).
#pragma once

#include <cassert>
#include <cstddef>
#include <cstdint>
#include <tuple>
#include <utility>
#include <vector>

#include "tessera/codec/edgebreaker/closed_mesh.h"

namespace tessera::codec::eb {

struct Loops {
  std::vector<std::uint32_t> vtx, next, prev, he, loop;
  std::vector<std::uint32_t> free_list;
  std::vector<std::uint64_t> size;  // per loop id
  std::uint32_t make(std::uint32_t v, std::uint32_t h, std::uint32_t l) {
    std::uint32_t n;
    if (!free_list.empty()) {
      n = free_list.back();
      free_list.pop_back();
      vtx[n] = v;
      he[n] = h;
      loop[n] = l;
    } else {
      n = static_cast<std::uint32_t>(vtx.size());
      vtx.push_back(v);
      next.push_back(kNone);
      prev.push_back(kNone);
      he.push_back(h);
      loop.push_back(l);
    }
    return n;
  }
  void release(std::uint32_t n) { free_list.push_back(n); }
  std::uint32_t new_loop(std::uint64_t s) {
    size.push_back(s);
    return static_cast<std::uint32_t>(size.size() - 1);
  }
  void relabel(std::uint32_t start, std::uint32_t l) {
    std::uint32_t x = start;
    do {
      loop[x] = l;
      x = next[x];
    } while (x != start);
  }

  // The way from one node to w: `steps` nodes walked, forward (along next) or backward.
  struct Way {
    std::uint32_t steps;
    bool forward;
  };
  // Split (w on the gate's own loop): walks forward from the gate's end m and backward from its start n in
  // lockstep; the first to reach w wins (forward on a tie). w must lie on the loop and differ from n and m.
  Way split_way(std::uint32_t n, std::uint32_t m, std::uint32_t w) const { return lockstep(m, n, w); }
  // Merge (w on the loop waiting on the stack with gate g): the same lockstep walk from g itself (0 steps when
  // g == w).
  Way merge_way(std::uint32_t g, std::uint32_t w) const { return g == w ? Way{0, true} : lockstep(g, g, w); }
  // One step forward from fw, then one backward from bw, until one of them lands on w.
  Way lockstep(std::uint32_t fw, std::uint32_t bw, std::uint32_t w) const {
    for (std::uint32_t k = 1;; ++k) {
      fw = next[fw];
      if (fw == w) return {k, true};
      bw = prev[bw];
      if (bw == w) return {k, false};
    }
  }

  // Splices the triangle T = (gate n -> m, apex node w, vertex v) in: n's half-edge becomes nt (T's edge n -> v),
  // a new node w2 for v (half-edge cv, T's edge v -> m, label l) goes between w's predecessor and m, and n links
  // to w. node_of_he maps half-edges to their loop node. Returns w2.
  std::uint32_t splice_apex(std::uint32_t n, std::uint32_t m, std::uint32_t w, std::uint32_t v, std::uint32_t nt,
                            std::uint32_t cv, std::uint32_t l, std::uint32_t* node_of_he) {
    const std::uint32_t w2 = make(v, cv, l);
    const std::uint32_t pw = prev[w];
    he[n] = nt;
    node_of_he[nt] = n;
    node_of_he[cv] = w2;
    next[n] = w, prev[w] = n, next[pw] = w2, prev[w2] = pw, next[w2] = m, prev[m] = w2;
    return w2;
  }

  // After a split's splice on loop L of size s: loop B = {w2, m .. pw}, loop A = {n, w .. p}; the walked part
  // (way.steps + 1 nodes) gets a new id. The smaller loop is continued and the larger one pushed with the gate of
  // its own edge of T (small loops close soon, which keeps the stack short and its indices small). Returns the
  // continued loop and, when it is loop A, its gate n (else kNone: the caller continues at m's predecessor).
  std::pair<std::uint32_t, std::uint32_t> split_loops(Way way, std::uint64_t s, std::uint32_t L, std::uint32_t n,
                                                      std::uint32_t w2,
                                                      std::vector<std::pair<std::uint32_t, std::uint32_t>>& stack) {
    std::uint32_t LA = L, LB = L;
    if (way.forward) {
      LB = new_loop(way.steps + 1);
      size[LA] = s - way.steps;
      relabel(w2, LB);
    } else {
      LA = new_loop(way.steps + 1);
      size[LB] = s - way.steps;
      relabel(n, LA);
    }
    if (size[LB] > size[LA]) {
      stack.emplace_back(w2, LB);
      return {LA, n};
    }
    stack.emplace_back(n, LA);
    return {LB, kNone};
  }

  // A merge of the gate's loop L (size s) with loop lw (size s2) waiting on the stack, before the splice: the
  // smaller of the two takes the other's id (relabelled from w or from n). Returns the joined loop's id, whose size
  // becomes s + s2 + 1.
  std::uint32_t merge_loops(std::uint32_t L, std::uint64_t s, std::uint32_t lw, std::uint64_t s2, std::uint32_t n,
                            std::uint32_t w) {
    std::uint32_t joined = L;
    if (s2 < s) {
      relabel(w, L);
    } else {
      relabel(n, lw);
      joined = lw;
    }
    size[joined] = s + s2 + 1;
    return joined;
  }
};

// The position of loop `l` on the stack of waiting loops (searched from the top). `l` must be on it.
inline std::size_t stack_position(const std::vector<std::pair<std::uint32_t, std::uint32_t>>& stack, std::uint32_t l) {
  std::size_t j = stack.size();
  while (j > 0 && stack[j - 1].second != l) --j;
  assert(j > 0);
  return j - 1;
}

}  // namespace tessera::codec::eb
