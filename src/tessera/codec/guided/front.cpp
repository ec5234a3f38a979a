// Front of the geometry-guided codec: the boundary loops of the conquered region (Rossignac's Edgebreaker,
// IEEE TVCG 1999, and the cut-border of Gumhold & Strasser, SIGGRAPH 1998) as doubly linked vertex occurrences.
//
// Departures: gates are taken from an explicit LIFO of front edges (each edge pushed when it is created, stale
// entries skipped by a version number), so splits and merges of loops are the same splice and no loop ids or
// offsets are needed: the third vertex of every triangle is named by its rank (guided_encoder.cpp), not by a
// position on a loop. Mesh-boundary edges stay on their loops, marked, and an occurrence whose two front
// edges are both marked leaves the candidate grid (Huang et al. keep every front vertex a candidate).
#include "tessera/codec/guided/front.h"

#include <cassert>

namespace tessera::codec::guided {

namespace {
inline std::uint64_t mix(std::uint64_t k) {
  k ^= k >> 33;
  k *= 0xff51afd7ed558ccdull;
  k ^= k >> 33;
  return k;
}
constexpr std::uint64_t kEmpty = ~0ull;
}  // namespace

std::uint32_t CellTable::find(std::uint64_t key) const {
  if (keys_.empty()) return kNone;
  const std::size_t mask = keys_.size() - 1;
  for (std::size_t i = mix(key) & mask;; i = (i + 1) & mask) {
    if (keys_[i] == key) return vals_[i];
    if (keys_[i] == kEmpty) return kNone;
  }
}

std::uint32_t CellTable::slot(std::uint64_t key) {
  if (2 * (count_ + 1) > keys_.size()) grow();
  const std::size_t mask = keys_.size() - 1;
  for (std::size_t i = mix(key) & mask;; i = (i + 1) & mask) {
    if (keys_[i] == key) return vals_[i];
    if (keys_[i] == kEmpty) {
      keys_[i] = key;
      vals_[i] = static_cast<std::uint32_t>(count_++);
      return vals_[i];
    }
  }
}

void CellTable::grow() {
  std::vector<std::uint64_t> ok = std::move(keys_);
  std::vector<std::uint32_t> ov = std::move(vals_);
  const std::size_t n = ok.empty() ? 64 : 2 * ok.size();
  keys_.assign(n, kEmpty);
  vals_.assign(n, 0);
  const std::size_t mask = n - 1;
  for (std::size_t j = 0; j < ok.size(); ++j) {
    if (ok[j] == kEmpty) continue;
    std::size_t i = mix(ok[j]) & mask;
    while (keys_[i] != kEmpty) i = (i + 1) & mask;
    keys_[i] = ok[j];
    vals_[i] = ov[j];
  }
}

void Front::grid_insert(std::uint32_t n) {
  const IVec3& p = pos[vtx[n]];
  const std::uint64_t key =
      cell_key(static_cast<std::uint32_t>(p[0]) >> shift, static_cast<std::uint32_t>(p[1]) >> shift,
               static_cast<std::uint32_t>(p[2]) >> shift);
  const std::uint32_t s = cells.slot(key);
  if (s >= head.size()) head.resize(s + 1, kNone);
  cslot[n] = s;
  cprev[n] = kNone;
  cnext[n] = head[s];
  if (head[s] != kNone) cprev[head[s]] = n;
  head[s] = n;
  in_grid[n] = 1;
  ++grid_count;
}

void Front::grid_remove(std::uint32_t n) {
  assert(in_grid[n]);
  if (cprev[n] != kNone) {
    cnext[cprev[n]] = cnext[n];
  } else {
    head[cslot[n]] = cnext[n];
  }
  if (cnext[n] != kNone) cprev[cnext[n]] = cprev[n];
  in_grid[n] = 0;
  --grid_count;
}

std::uint32_t Front::make(std::uint32_t v, std::uint32_t f, std::uint32_t third_v) {
  std::uint32_t n;
  if (!free_list.empty()) {
    n = free_list.back();
    free_list.pop_back();
  } else {
    n = static_cast<std::uint32_t>(vtx.size());
    vtx.push_back(0), fid.push_back(0), next.push_back(kNone), prev.push_back(kNone), third.push_back(0);
    cnt.push_back(0), ver.push_back(0), cnext.push_back(kNone), cprev.push_back(kNone), cslot.push_back(0);
    bnd.push_back(0), in_grid.push_back(0);
  }
  vtx[n] = v;
  fid[n] = f;
  third[n] = third_v;
  cnt[n] = 1;
  bnd[n] = 0;
  ++ver[n];
  grid_insert(n);
  return n;
}

void Front::release(std::uint32_t n) {
  if (in_grid[n]) grid_remove(n);
  ++ver[n];
  free_list.push_back(n);
}

std::uint32_t Front::seed(std::uint32_t v0, std::uint32_t f0, std::uint32_t v1, std::uint32_t f1, std::uint32_t v2,
                          std::uint32_t f2) {
  const std::uint32_t n0 = make(v0, f0, v2), n1 = make(v1, f1, v0), n2 = make(v2, f2, v1);
  next[n0] = n1, next[n1] = n2, next[n2] = n0;
  prev[n0] = n2, prev[n1] = n0, prev[n2] = n1;
  push(n2);
  push(n1);
  return n0;
}

std::uint32_t Front::add_new(std::uint32_t n, std::uint32_t v, std::uint32_t f) {
  const std::uint32_t m = next[n];
  const std::uint32_t w = make(v, f, vtx[n]);
  third[n] = vtx[m];
  bnd[n] = 0;
  ++ver[n];
  ++cnt[n], ++cnt[m];
  next[n] = w, prev[w] = n, next[w] = m, prev[m] = w;
  push(n);
  last_made = w;
  return w;
}

std::uint32_t Front::zip_left(std::uint32_t n) {
  const std::uint32_t m = next[n], p = prev[n];
  third[p] = vtx[n];
  bnd[p] = 0;
  ++ver[p];
  ++cnt[p], ++cnt[m];
  next[p] = m, prev[m] = p;
  release(n);
  return p;
}

std::uint32_t Front::zip_right(std::uint32_t n) {
  const std::uint32_t m = next[n], mm = next[m];
  third[n] = vtx[m];
  bnd[n] = 0;
  ++ver[n];
  ++cnt[n], ++cnt[mm];
  next[n] = mm, prev[mm] = n;
  release(m);
  return n;
}

std::uint32_t Front::close(std::uint32_t n) {
  const std::uint32_t m = next[n], p = prev[n];
  release(n), release(m), release(p);
  return kNone;
}

std::uint32_t Front::splice(std::uint32_t n, std::uint32_t w) {
  const std::uint32_t m = next[n];
  const std::uint32_t w2 = make(vtx[w], fid[w], vtx[n]);
  ++cnt[w];
  cnt[w2] = cnt[w];
  ++cnt[n], ++cnt[m];
  third[n] = vtx[m];
  bnd[n] = 0;
  ++ver[n];
  const std::uint32_t pw = prev[w];
  next[n] = w, prev[w] = n, next[pw] = w2, prev[w2] = pw, next[w2] = m, prev[m] = w2;
  push(n);
  last_made = w2;
  return w2;
}

std::uint32_t Front::boundary(std::uint32_t n) {
  bnd[n] = 1;
  ++ver[n];
  retire_if_done(n);
  retire_if_done(next[n]);
  return kNone;
}

std::uint32_t Front::pop_gate() {
  while (!stack.empty()) {
    const auto [n, v] = stack.back();
    stack.pop_back();
    if (ver[n] == v) return n;
  }
  return kNone;
}

}  // namespace tessera::codec::guided
