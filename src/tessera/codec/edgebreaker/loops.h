// The explicit boundary loops of an Edgebreaker traversal's conquered region (shared by the default encoder,
// encoder.cpp, and the fast codec's, codec/fast/fast_encoder.cpp): a pool of doubly linked nodes, one per vertex
// occurrence on a loop, each with the half-edge leaving it and its loop's id, plus the loops' sizes.
// Contract: make() reuses released nodes; relabel(start, l) walks the whole loop from `start` (O(loop size)).
#pragma once

#include <cstdint>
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
};

}  // namespace tessera::codec::eb
