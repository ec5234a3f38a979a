// The front of the geometry-guided codec: loops of vertex occurrences between the conquered and the free
// region, a LIFO of gate candidates, and a uniform hash grid over the front's candidate occurrences.
//
// Encoder and decoder run exactly the same Front operations (same node ids, same grid contents, same gate
// order), so every geometric decision taken on it is reproduced bit for bit. Conventions: node n stands for one
// occurrence of vertex vtx[n] on a loop; its outgoing front edge is vtx[n] -> vtx[next[n]], the conquered
// triangle on its left has third vertex third[n] (the active triangle when n is the gate), the free region lies
// on its right. A node is a ranking candidate (in the grid) until it is released or both its front edges are
// known mesh-boundary edges (then nothing more can attach to that occurrence).
// Complexity: every operation O(1) (expected, hash grid); memory O(peak front size + steps).
#pragma once

#include <array>
#include <cstdint>
#include <utility>
#include <vector>

namespace tessera::codec::guided {

constexpr std::uint32_t kNone = 0xFFFFFFFFu;
using IVec3 = std::array<std::int32_t, 3>;

// Open-addressing hash map from a 63-bit cell key to a dense slot index.
class CellTable {
 public:
  // Slot of `key`, creating it if absent.
  std::uint32_t slot(std::uint64_t key);
  // Slot of `key` or kNone.
  std::uint32_t find(std::uint64_t key) const;
  std::size_t size() const { return count_; }

 private:
  void grow();
  std::vector<std::uint64_t> keys_;
  std::vector<std::uint32_t> vals_;
  std::size_t count_ = 0;
};

// Cell key of a quantized position for cells of 2^shift units (coordinates < 2^(21 + shift)).
inline std::uint64_t cell_key(std::uint32_t cx, std::uint32_t cy, std::uint32_t cz) {
  return static_cast<std::uint64_t>(cx) | (static_cast<std::uint64_t>(cy) << 21) |
         (static_cast<std::uint64_t>(cz) << 42);
}

struct Front {
  // Per node.
  std::vector<std::uint32_t> vtx;  // vertex id in the caller's numbering (indexes `pos`)
  std::vector<std::uint32_t> fid;  // final (decoded) vertex id: tie-break and exclusion, same on both sides
  std::vector<std::uint32_t> next, prev, third, cnt, ver;
  std::vector<std::uint32_t> cnext, cprev, cslot;  // grid cell list
  std::vector<std::uint8_t> bnd, in_grid;
  std::vector<std::uint32_t> free_list;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> stack;  // (node, ver) gate candidates
  // Grid.
  CellTable cells;
  std::vector<std::uint32_t> head;  // per slot: first node
  std::uint32_t grid_count = 0;     // nodes in the grid
  int shift = 0;
  const IVec3* pos = nullptr;

  void init(const IVec3* positions, int cell_shift) {
    pos = positions;
    shift = cell_shift;
  }
  std::uint32_t alive_nodes() const { return static_cast<std::uint32_t>(vtx.size() - free_list.size()); }

  // Seed triangle (v0, v1, v2) (counter-clockwise): loop v0 -> v1 -> v2; returns the first gate (v0's node).
  std::uint32_t seed(std::uint32_t v0, std::uint32_t f0, std::uint32_t v1, std::uint32_t f1, std::uint32_t v2,
                     std::uint32_t f2);
  // The triangle (b, a, v) across gate n (a = vtx[n], b = vtx[next[n]]), each returning the next gate or kNone
  // (then pop_gate()).
  std::uint32_t add_new(std::uint32_t n, std::uint32_t v, std::uint32_t f);  // v unvisited: new node
  std::uint32_t zip_left(std::uint32_t n);                                   // v = vtx[prev[n]], edge v->a glued
  std::uint32_t zip_right(std::uint32_t n);                                  // v = vtx[next[next[n]]], b->v glued
  std::uint32_t close(std::uint32_t n);                                      // loop n, m, p of three
  std::uint32_t splice(std::uint32_t n, std::uint32_t w);                    // v = vtx[w], no edge glued
  std::uint32_t boundary(std::uint32_t n);                                   // gate is a mesh boundary edge
  // Next valid gate from the LIFO, or kNone when the component is finished.
  std::uint32_t pop_gate();
  // The node created by the last add_new/splice (the occurrence whose outgoing edge is v -> b).
  std::uint32_t last_made = kNone;

  template <class F>
  void for_cell(std::uint64_t key, F&& f) const {
    const std::uint32_t s = cells.find(key);
    if (s == kNone) return;
    for (std::uint32_t x = head[s]; x != kNone; x = cnext[x]) f(x);
  }
  template <class F>
  void for_all(F&& f) const {
    for (std::uint32_t x = 0; x < vtx.size(); ++x)
      if (in_grid[x]) f(x);
  }

 private:
  std::uint32_t make(std::uint32_t v, std::uint32_t f, std::uint32_t third_v);
  void release(std::uint32_t n);
  void grid_insert(std::uint32_t n);
  void grid_remove(std::uint32_t n);
  void push(std::uint32_t n) { stack.emplace_back(n, ver[n]); }
  void retire_if_done(std::uint32_t n) {
    if (in_grid[n] && bnd[n] && bnd[prev[n]]) grid_remove(n);
  }
};

}  // namespace tessera::codec::guided
