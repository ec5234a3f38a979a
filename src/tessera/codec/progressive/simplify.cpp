// Quadric-error-metric simplification (Garland & Heckbert, "Surface Simplification Using Quadric Error Metrics",
// SIGGRAPH 1997), full-edge collapses only (no virtual pairs: G&H's non-edge contractions change topology).
//
// Each vertex carries the quadric Q = sum of w (n.x + d)^2 over the planes of its incident faces (w = area + 0.3 x
// the mean face area, or 1 when an error bound is requested) plus, for every boundary edge, a penalty plane through
// the edge perpendicular to its face (G&H section 6; weight boundary_weight x edge length^2). An edge (u, v) costs min_p (Q_u + Q_v)(p): p
// solves the 3x3 system when it is well conditioned and near the edge, otherwise p is the minimiser on the segment
// [u, v] (which covers the endpoint and midpoint fallbacks). An edge collapses only if
//   - the link condition holds (Dey, Edelsbrunner, Guha, Nekhayev 1999, "Topology preserving edge contraction"):
//     the common neighbours of u and v are exactly the apexes of the faces on uv, with the boundary treated as a
//     virtual vertex joined to every boundary vertex (so an interior edge between two boundary vertices is refused),
//     plus the two closed cases where the vertex test is not enough (a tetrahedron, an isolated triangle);
//   - no surviving face around u or v turns its normal by >= 90 degrees or reaches zero area (G&H section 3.1).
// Order of collapses, two schemes:
//   - batched (default; the multiple-pass scheme of meshoptimizer's simplifier): each pass prices every edge,
//     radix-sorts them by cost and collapses them in that order among the cheapest (faces left to remove) / 2,
//     skipping edges whose endpoint already changed in the pass, so every price used is exact. A price is kept
//     per face corner until an endpoint moves and a refusal until an endpoint's star changes (collapse-count
//     stamps), so later passes re-price and re-test only around earlier collapses; a collapse reads the two
//     stars once into stack buffers for the link test, the flip test and the update;
//   - greedy (G&H's order): one 4-ary heap of edges; an entry records the versions of its two vertices and is
//     dropped on pop when either changed (lazy invalidation), so a collapse re-prices only the edges around the
//     surviving vertex; refused edges wait in a retry list re-priced when the heap runs dry.
// Either way face targets are met whenever the topology allows.
// Departures from the paper: placements off the edge are clamped to the segment and rounded to float (the output
// precision) before they are tested; vertices on non-manifold edges or with several fans are frozen instead of
// being contracted; adjacency is a per-vertex face list in one flat arena (merged lists are appended, the arena is
// compacted when it doubles), never a per-element allocation.
#include "tessera/codec/progressive/simplify.h"

#include "tessera/codec/progressive/quadric.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <new>
#include <limits>
#include <string>
#include <vector>

#include <fmt/format.h>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace tessera {
namespace {

// Allocator of the large flat arrays: a block of 1 MiB or more is 2 MiB-aligned, rounded up to whole 2 MiB and
// advised for transparent huge pages (Linux), so the collapse loop's scattered reads into the quadrics, the
// positions, the stars and the per-corner prices miss the TLB far less, and first touch faults once per 2 MiB
// instead of once per 4 KiB (page faults were ~12 % of a bunny00 run on the dev VM). Smaller blocks, and other
// systems, use std::allocator. Contents are unaffected, so is the output.
template <class T>
struct BigAlloc {
  using value_type = T;
  static constexpr std::size_t kHuge = std::size_t(2) << 20;
  BigAlloc() = default;
  template <class U>
  BigAlloc(const BigAlloc<U>&) noexcept {}
  T* allocate(std::size_t n) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    if (huge(n)) {
      const std::size_t size = (n * sizeof(T) + kHuge - 1) / kHuge * kHuge;
      void* p = std::aligned_alloc(kHuge, size);
      if (!p) throw std::bad_alloc();  // as std::allocator
      madvise(p, size, MADV_HUGEPAGE);
      return static_cast<T*>(p);
    }
#endif
    return std::allocator<T>().allocate(n);
  }
  void deallocate(T* p, std::size_t n) noexcept {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    if (huge(n)) {
      std::free(p);
      return;
    }
#endif
    std::allocator<T>().deallocate(p, n);
  }
  friend bool operator==(const BigAlloc&, const BigAlloc&) noexcept { return true; }

 private:
  static bool huge(std::size_t n) {
    constexpr std::size_t kMaxN = (std::numeric_limits<std::size_t>::max() - kHuge) / sizeof(T);
    return n >= (kHuge / 2 + sizeof(T) - 1) / sizeof(T) && n <= kMaxN;
  }
};
template <class T>
using BigVec = std::vector<T, BigAlloc<T>>;

struct Placement {
  double cost;
  Vec3d p;
};

// argmin of q over R^3 when well conditioned and within reach of the edge, else over the segment [a, b].
[[gnu::always_inline]] inline Placement place(const Quadric& q, const Vec3d& a, const Vec3d& b) {
  const Vec3d e = b - a;
  const double len2 = norm2(e);
  // Cofactors of the symmetric matrix A.
  const double c00 = q.a11 * q.a22 - q.a12 * q.a12;
  const double c01 = q.a02 * q.a12 - q.a01 * q.a22;
  const double c02 = q.a01 * q.a12 - q.a02 * q.a11;
  const double det = q.a00 * c00 + q.a01 * c01 + q.a02 * c02;
  const double scale = std::max({std::fabs(q.a00), std::fabs(q.a11), std::fabs(q.a22)});
  if (scale > 0 && std::fabs(det) > 1e-9 * scale * scale * scale) {
    const double c11 = q.a00 * q.a22 - q.a02 * q.a02;
    const double c12 = q.a01 * q.a02 - q.a00 * q.a12;
    const double c22 = q.a00 * q.a11 - q.a01 * q.a01;
    const double inv = -1.0 / det;
    const Vec3d p{inv * (c00 * q.b0 + c01 * q.b1 + c02 * q.b2), inv * (c01 * q.b0 + c11 * q.b1 + c12 * q.b2),
                  inv * (c02 * q.b0 + c12 * q.b1 + c22 * q.b2)};
    const Vec3d mid = (a + b) * 0.5;
    if (is_finite(p) && norm2(p - mid) <= 4.0 * len2) return {std::max(0.0, q.eval(p)), p};
  }
  // On the segment: f(t) = t^2 e.Ae + 2t e.(Aa + b) + f(0).
  const double eae = dot(e, q.apply(e));
  const double lin = dot(e, q.apply(a) + Vec3d{q.b0, q.b1, q.b2});
  double t = 0.5;
  if (eae > 1e-300) t = std::clamp(-lin / eae, 0.0, 1.0);
  const Vec3d p = a + e * t;
  return {std::max(0.0, q.eval(p)), p};
}

struct HeapEntry {
  float cost;
  std::uint32_t u, v;    // collapse u and v (v survives)
  std::uint16_t su, sv;  // low bits of the versions of u and v when priced
};
static_assert(sizeof(HeapEntry) == 16);

// 4-ary min-heap of edges (cheapest first, ties by ids for determinism): a node's four children are 64 bytes,
// one cache line, which roughly halves the cache misses of a binary heap at this size.
class EdgeHeap {
 public:
  bool empty() const { return a_.empty(); }
  void clear() { a_.clear(); }
  void reserve(std::size_t n) { a_.reserve(n); }
  void push_unordered(const HeapEntry& e) { a_.push_back(e); }
  void build() {
    if (a_.size() < 2) return;
    for (std::size_t i = (a_.size() - 2) / 4 + 1; i-- > 0;) sift_down(i);
  }
  void push(const HeapEntry& e) {
    a_.push_back(e);
    std::size_t i = a_.size() - 1;
    while (i > 0) {
      const std::size_t p = (i - 1) / 4;
      if (!less(e, a_[p])) break;
      a_[i] = a_[p];
      i = p;
    }
    a_[i] = e;
  }
  HeapEntry pop() {
    const HeapEntry top = a_[0];
    a_[0] = a_.back();
    a_.pop_back();
    if (!a_.empty()) sift_down(0);
    return top;
  }
  const std::vector<HeapEntry>& entries() const { return a_; }

 private:
  static bool less(const HeapEntry& a, const HeapEntry& b) {
    if (a.cost != b.cost) return a.cost < b.cost;
    if (a.u != b.u) return a.u < b.u;
    return a.v < b.v;
  }
  void sift_down(std::size_t i) {
    const HeapEntry e = a_[i];
    const std::size_t n = a_.size();
    for (;;) {
      const std::size_t c = 4 * i + 1;
      if (c >= n) break;
      std::size_t best = c;
      const std::size_t end = std::min(c + 4, n);
      for (std::size_t k = c + 1; k < end; ++k)
        if (less(a_[k], a_[best])) best = k;
      if (!less(a_[best], e)) break;
      a_[i] = a_[best];
      i = best;
    }
    a_[i] = e;
  }
  std::vector<HeapEntry> a_;
};

constexpr std::uint8_t kBoundary = 1, kLocked = 2, kDead = 4;

class Simplifier {
 public:
  Simplifier(const Mesh& mesh, const SimplifyOptions& opt) : opt_(opt) { load(mesh); }

  Mesh run(const Mesh& input, SimplifyStats& st);
  void run_greedy(std::uint64_t target, double limit);
  void run_batched(std::uint64_t target, double limit);

 private:
  void load(const Mesh& mesh);
  void classify_and_price();
  bool link_ok(std::uint32_t u, std::uint32_t v);
  bool flips(std::uint32_t u, std::uint32_t v, const Vec3d& p) const;
  void collapse(std::uint32_t u, std::uint32_t v, const Vec3d& p);
  // The alive faces around a vertex with their vertex triples, copied once to the stack and read by the link
  // test, the flip test and the collapse in turn (batched mode). false when the vertex has more than kMax faces.
  struct Star {
    static constexpr std::uint32_t kMax = 40;
    std::uint32_t n = 0;
    std::uint32_t face[kMax];
    std::uint32_t tri[kMax][3];
  };
  bool gather(std::uint32_t x, Star& s) const {
    s.n = 0;
    const std::uint32_t* l = arena_.data() + adj_begin_[x];
    for (std::uint32_t i = 0, k = adj_count_[x]; i < k; ++i) {
      const std::uint32_t f = l[i];
      if (!alive(f)) continue;
      if (s.n == Star::kMax) return false;
      s.face[s.n] = f;
      std::memcpy(s.tri[s.n], &tri_[3 * f], sizeof s.tri[0]);
      ++s.n;
    }
    return true;
  }
  enum class Outcome { kCollapsed, kLink, kFlip };
  Outcome try_collapse(std::uint32_t u, std::uint32_t v);
  void push_edges_of(std::uint32_t v);
  void compact_arena();
  std::uint32_t next_stamp() {
    if (stamp_ >= std::numeric_limits<std::uint32_t>::max() - 4) {
      std::fill(mark_.begin(), mark_.end(), 0u);
      stamp_ = 0;
    }
    stamp_ += 2;
    return stamp_;
  }
  // An entry is current while neither endpoint died or changed since it was priced.
  bool current(const HeapEntry& e) const {
    return !((flags_[e.u] | flags_[e.v]) & kDead) && static_cast<std::uint16_t>(version_[e.u]) == e.su &&
           static_cast<std::uint16_t>(version_[e.v]) == e.sv;
  }
  bool alive(std::uint32_t f) const { return face_alive_[f] != 0; }
  bool has_vertex(std::uint32_t f, std::uint32_t v) const {
    return tri_[3 * f] == v || tri_[3 * f + 1] == v || tri_[3 * f + 2] == v;
  }

  static constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
  SimplifyOptions opt_;
  bool unweighted_ = false;
  BigVec<std::uint32_t> inner_, orig_;  // input id -> internal id (kNone if unused), internal -> input
  BigVec<std::uint32_t> face_orig_;     // internal face -> input triangle index
  // Positions in float, as in the mesh and the output (half the cache lines of double); all arithmetic on them
  // is in double through P().
  BigVec<Vec3f> pos_;
  Vec3d P(std::uint32_t v) const { return Vec3d(pos_[v]); }
  // A placement as it will be stored: tests and the collapse see the vertex the output will have.
  static Vec3d rounded(const Vec3d& p) { return Vec3d(Vec3f(p)); }
  BigVec<Quadric> quad_;
  BigVec<std::uint32_t> tri_;
  BigVec<std::uint8_t> face_alive_;
  BigVec<std::uint8_t> degenerate_;  // faces with a repeated index: kept verbatim, not in adjacency
  BigVec<std::uint32_t> adj_begin_, adj_count_, arena_, spare_;
  std::size_t arena_limit_ = 0;
  BigVec<std::uint32_t> version_, mark_;
  // Batched mode: collapse count at which a vertex last moved (survivor) / its star last changed (any incident
  // face rewritten or removed, or a neighbour moved). Cached prices and refusals are keyed on these.
  BigVec<std::uint32_t> moved_at_, ring_at_;
  BigVec<std::uint8_t> flags_;
  std::uint32_t stamp_ = 0;
  EdgeHeap heap_;
  BigVec<HeapEntry> retry_;
  std::uint64_t faces_alive_ = 0;
  std::uint64_t triangulated_ = 0, collapses_ = 0, rej_link_ = 0, rej_flip_ = 0, rej_locked_ = 0, locked_ = 0;
  double max_cost_ = 0;
};

void Simplifier::load(const Mesh& mesh) {
  unweighted_ = opt_.max_error > 0;
  if (mesh.all_triangles()) {
    tri_.resize(mesh.num_corners());
    for (std::size_t i = 0; i < tri_.size(); ++i) tri_[i] = mesh.indices()[i].value;
  } else {
    tri_.reserve(3 * (mesh.num_corners() - 2 * mesh.num_faces()));
    for (std::uint32_t f = 0; f < mesh.num_faces(); ++f) {
      const auto vs = mesh.face(FaceId(f));
      if (vs.size() > 3) ++triangulated_;
      for (std::size_t k = 1; k + 1 < vs.size(); ++k) {
        tri_.push_back(vs[0].value);
        tri_.push_back(vs[k].value);
        tri_.push_back(vs[k + 1].value);
      }
    }
  }
  // Faces in Morton order of their centroids (input files are often scrambled: on the bunny, consecutive faces
  // are ~10^4 vertex ids apart), then internal vertex ids in order of first use by a face: the per-pass scans in
  // face order then touch vertex data almost sequentially. Unreferenced vertices get no internal id (they are not
  // in the output). Output faces go back to input order through face_orig_.
  {
    const std::size_t nf = tri_.size() / 3;
    const Box3 box = mesh.bounding_box();
    const Vec3d lo(box.min);
    const Vec3d ext = Vec3d(box.max) - lo;
    const double inv = 1.0 / std::max({ext.x, ext.y, ext.z, 1e-30});
    auto spread = [](std::uint32_t x) {  // 10 bits -> every third of 30
      x &= 1023u;
      x = (x | (x << 16)) & 0x030000FFu;
      x = (x | (x << 8)) & 0x0300F00Fu;
      x = (x | (x << 4)) & 0x030C30C3u;
      x = (x | (x << 2)) & 0x09249249u;
      return x;
    };
    BigVec<std::uint64_t> keys(nf), tmp(nf);
    for (std::size_t f = 0; f < nf; ++f) {
      Vec3d c{0, 0, 0};
      for (int j = 0; j < 3; ++j) c += Vec3d(mesh.positions()[tri_[3 * f + j]]);
      const Vec3d q = (c * (1.0 / 3.0) - lo) * (1023.0 * inv);
      const auto qi = [](double t) { return static_cast<std::uint32_t>(std::clamp(t, 0.0, 1023.0)); };
      const std::uint32_t code = spread(qi(q.x)) | (spread(qi(q.y)) << 1) | (spread(qi(q.z)) << 2);
      keys[f] = (std::uint64_t(code) << 32) | f;
    }
    for (int shift = 32; shift < 62; shift += 10) {  // stable LSD radix on the 30 code bits
      std::uint32_t count[1024 + 1] = {};
      for (std::uint64_t k : keys) ++count[((k >> shift) & 1023) + 1];
      for (int b = 0; b < 1024; ++b) count[b + 1] += count[b];
      for (std::uint64_t k : keys) tmp[count[(k >> shift) & 1023]++] = k;
      keys.swap(tmp);
    }
    BigVec<std::uint32_t> sorted(tri_.size());
    face_orig_.resize(nf);
    for (std::size_t i = 0; i < nf; ++i) {
      const std::uint32_t f = static_cast<std::uint32_t>(keys[i]);
      face_orig_[i] = f;
      for (int j = 0; j < 3; ++j) sorted[3 * i + j] = tri_[3 * f + j];
    }
    tri_.swap(sorted);
  }
  inner_.assign(mesh.num_vertices(), kNone);
  orig_.clear();
  orig_.reserve(mesh.num_vertices());
  for (std::uint32_t& x : tri_) {
    if (inner_[x] == kNone) {
      inner_[x] = static_cast<std::uint32_t>(orig_.size());
      orig_.push_back(x);
    }
    x = inner_[x];
  }
  const std::size_t nv = orig_.size();
  pos_.resize(nv);
  for (std::size_t i = 0; i < nv; ++i) pos_[i] = mesh.positions()[orig_[i]];
  const std::size_t nf = tri_.size() / 3;
  face_alive_.assign(nf, 1);
  degenerate_.assign(nf, 0);
  faces_alive_ = nf;
  flags_.assign(nv, 0);
  if (opt_.greedy) {
    version_.assign(nv, 0);
  } else {
    moved_at_.assign(nv, 0);
    ring_at_.assign(nv, 0);
  }
  mark_.assign(nv, 0);
  quad_.assign(nv, Quadric{});
  // Vertex -> faces (CSR in the arena); degenerate faces are left out and freeze their vertices.
  adj_begin_.assign(nv + 1, 0);
  adj_count_.assign(nv, 0);
  for (std::size_t f = 0; f < nf; ++f) {
    const std::uint32_t a = tri_[3 * f], b = tri_[3 * f + 1], c = tri_[3 * f + 2];
    if (a == b || b == c || a == c) {
      degenerate_[f] = 1;
      flags_[a] |= kLocked; flags_[b] |= kLocked; flags_[c] |= kLocked;
      continue;
    }
    ++adj_count_[a]; ++adj_count_[b]; ++adj_count_[c];
  }
  std::uint32_t run = 0;
  for (std::size_t v = 0; v < nv; ++v) {
    adj_begin_[v] = run;
    run += adj_count_[v];
  }
  arena_.resize(run);
  std::fill(adj_count_.begin(), adj_count_.end(), 0u);
  for (std::uint32_t f = 0; f < nf; ++f) {
    if (degenerate_[f]) continue;
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t v = tri_[3 * f + k];
      arena_[adj_begin_[v] + adj_count_[v]++] = f;
    }
  }
  adj_begin_.resize(nv);
  arena_limit_ = 2 * arena_.size() + 1024;
  arena_.reserve(arena_limit_);  // appends never reallocate; compaction swaps with spare_
}

// Marks boundary / frozen vertices, accumulates face and boundary quadrics, and fills the heap.
void Simplifier::classify_and_price() {
  const std::size_t nv = pos_.size();
  BigVec<std::uint32_t> cnt(nv, 0);  // faces shared with the current vertex, per neighbour
  std::vector<std::array<std::uint32_t, 3>> fan;  // per face around the vertex: after v, before v, visited
  // Face planes, weighted by area plus 0.3 x the mean face area (pure area weighting lets many small faces on a
  // thin feature be outvoted; the floor lowered the max Hausdorff error on 9 of the 11 dev meshes, see bench/).
  double total_area = 0;
  std::size_t counted = 0;
  for (std::uint32_t f = 0; f < tri_.size() / 3; ++f) {
    if (degenerate_[f]) continue;
    const std::uint32_t a = tri_[3 * f], b = tri_[3 * f + 1], c = tri_[3 * f + 2];
    total_area += 0.5 * norm(cross(P(b) - P(a), P(c) - P(a)));
    ++counted;
  }
  const double area_floor = counted ? 0.3 * total_area / double(counted) : 0.0;
  for (std::uint32_t f = 0; f < tri_.size() / 3; ++f) {
    if (degenerate_[f]) continue;
    const std::uint32_t a = tri_[3 * f], b = tri_[3 * f + 1], c = tri_[3 * f + 2];
    const Vec3d n = cross(P(b) - P(a), P(c) - P(a));
    const double len = norm(n);
    if (!(len > 0)) continue;
    const Vec3d un = n / len;
    const double d = -dot(un, P(a));
    const double w = unweighted_ ? 1.0 : 0.5 * len + area_floor;
    Quadric q;
    q.add_plane(un, d, w);
    quad_[a] += q; quad_[b] += q; quad_[c] += q;
  }
  for (std::uint32_t v = 0; v < nv; ++v) {
    const std::uint32_t* fl = arena_.data() + adj_begin_[v];
    const std::uint32_t k = adj_count_[v];
    if (k == 0) continue;
    bool nonmanifold = false;
    for (std::uint32_t i = 0; i < k; ++i)
      for (int j = 0; j < 3; ++j) {
        const std::uint32_t w = tri_[3 * fl[i] + j];
        if (w != v) ++cnt[w];
      }
    std::uint32_t boundary_edges = 0;
    for (std::uint32_t i = 0; i < k; ++i) {
      const std::uint32_t f = fl[i];
      for (int j = 0; j < 3; ++j) {
        const std::uint32_t w = tri_[3 * f + j];
        if (w == v) continue;
        if (cnt[w] > 2) nonmanifold = true;
        if (cnt[w] == 1) {
          ++boundary_edges;
          // Penalty plane once per boundary edge: from the endpoint that starts the half-edge.
          const std::uint32_t from = tri_[3 * f + (j + 2) % 3];
          if (from == v) {
            const Vec3d e = P(w) - P(v);
            const Vec3d fn = cross(P(tri_[3 * f + 1]) - P(tri_[3 * f]), P(tri_[3 * f + 2]) - P(tri_[3 * f]));
            Vec3d n = cross(e, fn);
            const double len = norm(n);
            if (len > 0) {
              n = n / len;
              const double w8 = opt_.boundary_weight * (unweighted_ ? 1.0 : norm2(e));
              Quadric q;
              q.add_plane(n, -dot(n, P(v)), w8);
              quad_[v] += q;
              quad_[w] += q;
            }
          }
        }
      }
    }
    if (boundary_edges > 0) flags_[v] |= kBoundary;
    if (!nonmanifold && boundary_edges != 0 && boundary_edges != 2) nonmanifold = true;
    if (!nonmanifold) {
      // One fan? Walk across shared edges from the first face in both directions, on a local copy of each
      // face's two other vertices (after v, before v).
      fan.resize(k);
      for (std::uint32_t i = 0; i < k; ++i) {
        const std::uint32_t* t = &tri_[3 * fl[i]];
        const int iv = t[0] == v ? 0 : (t[1] == v ? 1 : 2);
        fan[i] = {t[(iv + 1) % 3], t[(iv + 2) % 3], 0};
      }
      std::uint32_t visited = 1;
      fan[0][2] = 1;
      for (int dir = 0; dir < 2; ++dir) {
        std::uint32_t cur = 0;
        std::uint32_t w = fan[0][dir];
        for (;;) {
          std::uint32_t nxt = k;
          for (std::uint32_t i = 0; i < k; ++i)
            if (i != cur && (fan[i][0] == w || fan[i][1] == w)) {
              nxt = i;
              break;
            }
          if (nxt == k || fan[nxt][2]) break;
          fan[nxt][2] = 1;
          ++visited;
          // Continue across the other edge of the next face.
          w = fan[nxt][0] == w ? fan[nxt][1] : fan[nxt][0];
          cur = nxt;
        }
      }
      if (visited != k) nonmanifold = true;
    }
    if (nonmanifold) flags_[v] |= kLocked;
    for (std::uint32_t i = 0; i < k; ++i)
      for (int j = 0; j < 3; ++j) cnt[tri_[3 * fl[i] + j]] = 0;
  }
  for (std::uint32_t v = 0; v < nv; ++v)
    if (flags_[v] & kLocked) ++locked_;
  if (!opt_.greedy) return;
  // Greedy mode: every edge once, from its lower endpoint, into the heap.
  heap_.reserve(3 * pos_.size() + 16);
  for (std::uint32_t v = 0; v < nv; ++v) {
    const std::uint32_t s = next_stamp();
    const std::uint32_t* fl = arena_.data() + adj_begin_[v];
    for (std::uint32_t i = 0; i < adj_count_[v]; ++i)
      for (int j = 0; j < 3; ++j) {
        const std::uint32_t w = tri_[3 * fl[i] + j];
        if (w <= v || mark_[w] == s) continue;
        mark_[w] = s;
        if ((flags_[v] | flags_[w]) & kLocked) {
          ++rej_locked_;
          continue;
        }
        const Placement pl = place(quad_[v] + quad_[w], P(v), P(w));
        heap_.push_unordered({static_cast<float>(pl.cost), v, w, 0, 0});
      }
  }
}

bool Simplifier::link_ok(std::uint32_t u, std::uint32_t v) {
  const std::uint32_t s = next_stamp();
  std::uint32_t shared = 0, common = 0, fu = 0, fv = 0;
  const std::uint32_t* lu = arena_.data() + adj_begin_[u];
  for (std::uint32_t i = 0; i < adj_count_[u]; ++i) {
    const std::uint32_t f = lu[i];
    if (!alive(f)) continue;
    ++fu;
    if (has_vertex(f, v)) ++shared;
    for (int j = 0; j < 3; ++j) mark_[tri_[3 * f + j]] = s;
  }
  const std::uint32_t* lv = arena_.data() + adj_begin_[v];
  for (std::uint32_t i = 0; i < adj_count_[v]; ++i) {
    const std::uint32_t f = lv[i];
    if (!alive(f)) continue;
    ++fv;
    for (int j = 0; j < 3; ++j) {
      const std::uint32_t w = tri_[3 * f + j];
      if (w == u || w == v) continue;
      if (mark_[w] == s) {
        ++common;
        mark_[w] = s + 1;
      }
    }
  }
  if (shared == 0 || shared > 2 || common != shared) return false;
  const bool bu = flags_[u] & kBoundary, bv = flags_[v] & kBoundary;
  if (bu && bv && shared != 1) return false;                 // interior edge between two boundary vertices
  if (shared == 2 && !bu && !bv && fu == 3 && fv == 3) return false;  // a tetrahedron
  if (shared == 1 && fu == 1 && fv == 1) return false;       // an isolated triangle
  return true;
}

bool Simplifier::flips(std::uint32_t u, std::uint32_t v, const Vec3d& p) const {
  for (int side = 0; side < 2; ++side) {
    const std::uint32_t moving = side == 0 ? u : v, other = side == 0 ? v : u;
    const std::uint32_t* l = arena_.data() + adj_begin_[moving];
    for (std::uint32_t i = 0; i < adj_count_[moving]; ++i) {
      const std::uint32_t f = l[i];
      if (!alive(f) || has_vertex(f, other)) continue;
      const std::uint32_t* t = &tri_[3 * f];
      const Vec3d a = P(t[0]), b = P(t[1]), c = P(t[2]);
      const Vec3d n_old = cross(b - a, c - a);
      const double l_old = norm2(n_old);
      if (!(l_old > 0)) continue;  // already degenerate: nothing to flip
      const Vec3d a2 = t[0] == moving ? p : a, b2 = t[1] == moving ? p : b, c2 = t[2] == moving ? p : c;
      const Vec3d n_new = cross(b2 - a2, c2 - a2);
      const double l_new = norm2(n_new);
      if (!(l_new > 1e-12 * l_old)) return true;
      if (dot(n_old, n_new) <= opt_.max_normal_turn_cos * std::sqrt(l_old * l_new)) return true;
    }
  }
  return false;
}

void Simplifier::collapse(std::uint32_t u, std::uint32_t v, const Vec3d& p) {
  pos_[v] = Vec3f(p);
  quad_[v] += quad_[u];
  flags_[v] |= flags_[u] & kBoundary;
  flags_[u] |= kDead;
  const bool stamp = !moved_at_.empty();
  if (!stamp) {
    ++version_[u];
    ++version_[v];
  }
  const std::uint32_t now = static_cast<std::uint32_t>(collapses_ + 1);
  if (stamp) moved_at_[v] = now;
  const std::uint32_t cu = adj_count_[u], cv = adj_count_[v];
  if (arena_.size() + cu + cv > arena_limit_) compact_arena();
  const std::size_t base = arena_.size();
  arena_.resize(base + adj_count_[u] + adj_count_[v]);
  std::size_t n = base;
  for (std::uint32_t i = 0; i < adj_count_[u]; ++i) {
    const std::uint32_t f = arena_[adj_begin_[u] + i];
    if (!alive(f)) continue;
    std::uint32_t* t = &tri_[3 * f];
    if (stamp) ring_at_[t[0]] = ring_at_[t[1]] = ring_at_[t[2]] = now;
    if (t[0] == v || t[1] == v || t[2] == v) {
      face_alive_[f] = 0;
      --faces_alive_;
      continue;
    }
    for (int j = 0; j < 3; ++j)
      if (t[j] == u) t[j] = v;
    arena_[n++] = f;
  }
  for (std::uint32_t i = 0; i < adj_count_[v]; ++i) {
    const std::uint32_t f = arena_[adj_begin_[v] + i];
    if (!alive(f)) continue;
    arena_[n++] = f;
    if (stamp) {
      const std::uint32_t* t = &tri_[3 * f];
      ring_at_[t[0]] = ring_at_[t[1]] = ring_at_[t[2]] = now;
    }
  }
  arena_.resize(n);
  adj_begin_[v] = static_cast<std::uint32_t>(base);
  adj_count_[v] = static_cast<std::uint32_t>(n - base);
  adj_count_[u] = 0;
  ++collapses_;
}

// link_ok + place + flips + collapse on one copy of the two stars (the same tests, see those functions).
Simplifier::Outcome Simplifier::try_collapse(std::uint32_t u, std::uint32_t v) {
  Star su, sv;
  if (!gather(u, su) || !gather(v, sv)) {  // rare high-valence vertices: the general path
    if (!link_ok(u, v)) return Outcome::kLink;
    const Placement pl = place(quad_[u] + quad_[v], P(u), P(v));
    if (flips(u, v, rounded(pl.p))) return Outcome::kFlip;
    max_cost_ = std::max(max_cost_, pl.cost);
    collapse(u, v, pl.p);
    return Outcome::kCollapsed;
  }
  auto has = [](const std::uint32_t* t, std::uint32_t x) { return t[0] == x || t[1] == x || t[2] == x; };
  // Link condition.
  const std::uint32_t s = next_stamp();
  std::uint32_t shared = 0, common = 0;
  for (std::uint32_t i = 0; i < su.n; ++i) {
    const std::uint32_t* t = su.tri[i];
    shared += has(t, v);
    mark_[t[0]] = s;
    mark_[t[1]] = s;
    mark_[t[2]] = s;
  }
  for (std::uint32_t i = 0; i < sv.n; ++i)
    for (int j = 0; j < 3; ++j) {
      const std::uint32_t w = sv.tri[i][j];
      if (w != u && w != v && mark_[w] == s) {
        ++common;
        mark_[w] = s + 1;
      }
    }
  if (shared == 0 || shared > 2 || common != shared) return Outcome::kLink;
  const bool bu = flags_[u] & kBoundary, bv = flags_[v] & kBoundary;
  if (bu && bv && shared != 1) return Outcome::kLink;
  if (shared == 2 && !bu && !bv && su.n == 3 && sv.n == 3) return Outcome::kLink;
  if (shared == 1 && su.n == 1 && sv.n == 1) return Outcome::kLink;
  // Placement and flip test.
  Placement pl = place(quad_[u] + quad_[v], P(u), P(v));
  pl.p = rounded(pl.p);
  for (int side = 0; side < 2; ++side) {
    const Star& st = side == 0 ? su : sv;
    const std::uint32_t moving = side == 0 ? u : v, other = side == 0 ? v : u;
    for (std::uint32_t i = 0; i < st.n; ++i) {
      const std::uint32_t* t = st.tri[i];
      if (has(t, other)) continue;
      const Vec3d a = P(t[0]), b = P(t[1]), c = P(t[2]);
      const Vec3d n_old = cross(b - a, c - a);
      const double l_old = norm2(n_old);
      if (!(l_old > 0)) continue;
      const Vec3d a2 = t[0] == moving ? pl.p : a, b2 = t[1] == moving ? pl.p : b, c2 = t[2] == moving ? pl.p : c;
      const Vec3d n_new = cross(b2 - a2, c2 - a2);
      const double l_new = norm2(n_new);
      if (!(l_new > 1e-12 * l_old)) return Outcome::kFlip;
      if (dot(n_old, n_new) <= opt_.max_normal_turn_cos * std::sqrt(l_old * l_new)) return Outcome::kFlip;
    }
  }
  // Collapse u into v.
  max_cost_ = std::max(max_cost_, pl.cost);
  pos_[v] = Vec3f(pl.p);
  quad_[v] += quad_[u];
  flags_[v] |= flags_[u] & kBoundary;
  flags_[u] |= kDead;
  const std::uint32_t now = static_cast<std::uint32_t>(collapses_ + 1);
  moved_at_[v] = now;
  if (arena_.size() + su.n + sv.n > arena_limit_) compact_arena();
  const std::size_t base = arena_.size();
  arena_.resize(base + su.n + sv.n);
  std::size_t n = base;
  for (std::uint32_t i = 0; i < su.n; ++i) {
    const std::uint32_t* t = su.tri[i];
    ring_at_[t[0]] = ring_at_[t[1]] = ring_at_[t[2]] = now;
    const std::uint32_t f = su.face[i];
    if (has(t, v)) {
      face_alive_[f] = 0;
      --faces_alive_;
      continue;
    }
    for (int j = 0; j < 3; ++j)
      if (t[j] == u) tri_[3 * f + j] = v;
    arena_[n++] = f;
  }
  for (std::uint32_t i = 0; i < sv.n; ++i) {
    const std::uint32_t* t = sv.tri[i];
    if (has(t, u)) continue;  // removed above
    ring_at_[t[0]] = ring_at_[t[1]] = ring_at_[t[2]] = now;
    arena_[n++] = sv.face[i];
  }
  arena_.resize(n);
  adj_begin_[v] = static_cast<std::uint32_t>(base);
  adj_count_[v] = static_cast<std::uint32_t>(n - base);
  adj_count_[u] = 0;
  ++collapses_;
  return Outcome::kCollapsed;
}

void Simplifier::compact_arena() {
  BigVec<std::uint32_t>& fresh = spare_;
  fresh.clear();
  fresh.reserve(arena_limit_);
  for (std::size_t v = 0; v < pos_.size(); ++v) {
    const std::uint32_t b = adj_begin_[v], c = adj_count_[v];
    adj_begin_[v] = static_cast<std::uint32_t>(fresh.size());
    for (std::uint32_t i = 0; i < c; ++i)
      if (alive(arena_[b + i])) fresh.push_back(arena_[b + i]);
    adj_count_[v] = static_cast<std::uint32_t>(fresh.size() - adj_begin_[v]);
  }
  arena_.swap(fresh);
  if (2 * arena_.size() + 1024 > arena_limit_) {
    arena_limit_ = 2 * arena_.size() + 1024;
    arena_.reserve(arena_limit_);
  }
}

void Simplifier::push_edges_of(std::uint32_t v) {
  const std::uint32_t s = next_stamp();
  mark_[v] = s;
  const std::uint32_t* l = arena_.data() + adj_begin_[v];
  for (std::uint32_t i = 0; i < adj_count_[v]; ++i) {
    const std::uint32_t* t = &tri_[3 * l[i]];
    for (int j = 0; j < 3; ++j) {
      const std::uint32_t w = t[j];
      if (mark_[w] == s) continue;
      mark_[w] = s;
      if (flags_[w] & (kLocked | kDead)) continue;
      const Placement pl = place(quad_[v] + quad_[w], P(v), P(w));
      heap_.push({static_cast<float>(pl.cost), w, v, static_cast<std::uint16_t>(version_[w]),
                  static_cast<std::uint16_t>(version_[v])});
    }
  }
}

void Simplifier::run_greedy(std::uint64_t target, double limit) {
  heap_.build();
  std::uint64_t collapses_at_refill = 0;
  for (int round = 0; round < 64 && faces_alive_ > target; ++round) {
    while (!heap_.empty() && faces_alive_ > target) {
      const HeapEntry e = heap_.pop();
      if (!current(e)) continue;
      const Placement pl = place(quad_[e.u] + quad_[e.v], P(e.u), P(e.v));
      if (pl.cost > limit) {
        heap_.clear();
        break;
      }
      if (!link_ok(e.u, e.v)) {
        ++rej_link_;
        retry_.push_back(e);
        continue;
      }
      if (flips(e.u, e.v, rounded(pl.p))) {
        ++rej_flip_;
        retry_.push_back(e);
        continue;
      }
      max_cost_ = std::max(max_cost_, pl.cost);
      collapse(e.u, e.v, pl.p);
      push_edges_of(e.v);
    }
    if (faces_alive_ <= target || collapses_ == collapses_at_refill) break;
    collapses_at_refill = collapses_;
    // Re-price the refused edges that are still current; a nearby collapse may have made them legal.
    heap_.clear();
    for (const HeapEntry& e : retry_)
      if (current(e)) heap_.push_unordered(e);
    retry_.clear();
    if (heap_.empty()) break;
    heap_.build();
  }
}

// Passes over all edges: price every edge, radix-sort by cost, then collapse in that order among the cheapest
// (faces still to remove) / 2 edges, skipping edges whose endpoint already changed in this pass (so every price
// used is exact). A pass that collapses nothing under that cost cut is repeated without the cut; a pass that
// collapses nothing at all ends the run. An edge is named by the face corner it starts from; a corner keeps its
// last price while neither endpoint moved (the price depends on their quadrics and positions only) and its last
// refusal while neither endpoint's star changed (the link and flip tests read nothing else), so later passes
// re-price and re-test only the edges near the previous pass's collapses.
void Simplifier::run_batched(std::uint64_t target, double limit) {
  const std::size_t nv = pos_.size();
  const std::size_t nf = tri_.size() / 3;
  BigVec<std::uint32_t> touched(nv, 0);
  struct Price {
    float cost;
    std::uint32_t at;  // collapse count when priced (kNone: never)
  };
  BigVec<Price> price(3 * nf, Price{0.0f, kNone});
  BigVec<std::uint32_t> refused_at(3 * nf, kNone);
  struct Candidate {
    std::uint32_t cost_bits, corner;
  };
  BigVec<Candidate> cand, tmp;
  BigVec<std::uint32_t> hist;
  cand.reserve(3 * nf / 2 + 16);
  BigVec<std::uint32_t> live;  // faces alive and not degenerate, in memory order (dead ones leave each pass)
  live.reserve(nf);
  for (std::uint32_t f = 0; f < nf; ++f)
    if (face_alive_[f] && !degenerate_[f]) live.push_back(f);
  auto next_corner = [](std::uint32_t c) { return c % 3 == 2 ? c - 2 : c + 1; };
  // Refused since its last test and nothing around it changed: the same tests would refuse it again.
  auto still_refused = [&](std::uint32_t c, std::uint32_t u, std::uint32_t v) {
    const std::uint32_t r = refused_at[c];
    return r != kNone && ring_at_[u] <= r && ring_at_[v] <= r;
  };
  for (std::uint32_t pass = 1; faces_alive_ > target; ++pass) {
    // Every edge from the face where it runs from the lower to the higher id (unique on a consistently oriented
    // manifold edge); a boundary edge running downwards is taken too (both ends are boundary vertices; interior
    // edges taken twice this way are refused by the link test). Faces are scanned in memory order.
    cand.clear();
    const std::uint32_t clock = static_cast<std::uint32_t>(collapses_);
    std::size_t nl = 0;
    for (const std::uint32_t f : live) {
      if (!face_alive_[f]) continue;
      live[nl++] = f;
      const std::uint32_t* t = &tri_[3 * f];
      for (std::uint32_t j = 0; j < 3; ++j) {
        std::uint32_t u = t[j], v = t[j == 2 ? 0 : j + 1];
        if (u > v) {
          if (!(flags_[u] & flags_[v] & kBoundary)) continue;
          std::swap(u, v);
        }
        if ((flags_[u] | flags_[v]) & kLocked) continue;
        const std::uint32_t c = 3 * f + j;
        float fc;
        Price& pr = price[c];
        if (pr.at != kNone && moved_at_[u] <= pr.at && moved_at_[v] <= pr.at) {
          fc = pr.cost;
        } else {
          const Placement pl = place(quad_[u] + quad_[v], P(u), P(v));
          fc = pl.cost > limit ? std::numeric_limits<float>::infinity() : static_cast<float>(pl.cost);
          pr = {fc, clock};
        }
        if (!(fc < std::numeric_limits<float>::infinity())) continue;  // above the error limit
        std::uint32_t bits;
        std::memcpy(&bits, &fc, 4);
        cand.push_back({bits, c});
      }
    }
    live.resize(nl);
    if (cand.empty()) break;
    // LSD radix sort on the cost bits (non-negative floats order like their bit patterns); stable, so ties keep
    // face order and the result is deterministic.
    // The three digit histograms in one read; a digit all keys share needs no scatter.
    tmp.resize(cand.size());
    hist.assign(3 * 2048, 0);
    for (const Candidate& c : cand) {
      ++hist[c.cost_bits & 2047];
      ++hist[2048 + ((c.cost_bits >> 11) & 2047)];
      ++hist[4096 + (c.cost_bits >> 22)];
    }
    for (int d = 0; d < 3; ++d) {
      std::uint32_t* count = hist.data() + 2048 * d;
      const int shift = 11 * d;
      if (count[(cand[0].cost_bits >> shift) & 2047] == cand.size()) continue;
      std::uint32_t run = 0;
      for (int k = 0; k < 2048; ++k) {
        const std::uint32_t x = count[k];
        count[k] = run;
        run += x;
      }
      for (const Candidate& c : cand) tmp[count[(c.cost_bits >> shift) & 2047]++] = c;
      cand.swap(tmp);
    }
    const std::uint64_t need = faces_alive_ - target;
    const std::size_t cut_index = std::min<std::size_t>(cand.size() - 1, std::max<std::uint64_t>(1, need / 2));
    const std::uint32_t cut = cand[cut_index].cost_bits;
    const std::uint64_t collapses_before = collapses_;
    for (int full = 0; full < 2 && collapses_ == collapses_before; ++full) {
      const std::size_t n = cand.size();
      for (std::size_t i = 0; i < n; ++i) {
        const Candidate& c = cand[i];
        if (faces_alive_ <= target) break;
        if (!full && c.cost_bits > cut) break;
        const std::uint32_t f = c.corner / 3;
        if (!face_alive_[f]) continue;
        const std::uint32_t a = tri_[c.corner], b = tri_[next_corner(c.corner)];
        // An endpoint changed in this pass (a rewritten corner holds a survivor, which is touched).
        if (touched[a] == pass || touched[b] == pass || ((flags_[a] | flags_[b]) & kDead)) continue;
        const std::uint32_t u = std::min(a, b), v = std::max(a, b);
        // Refused edges stay in the order (they count for the cost cut) but are not tested again while their
        // neighbourhood is unchanged, also within a pass.
        if (still_refused(c.corner, u, v)) continue;
        const Outcome o = try_collapse(u, v);
        if (o != Outcome::kCollapsed) {
          ++(o == Outcome::kLink ? rej_link_ : rej_flip_);
          refused_at[c.corner] = static_cast<std::uint32_t>(collapses_);
          continue;
        }
        touched[v] = pass;
      }
    }
    if (collapses_ == collapses_before) break;
  }
}

Mesh Simplifier::run(const Mesh& input, SimplifyStats& st) {
  classify_and_price();
  const std::uint64_t target = opt_.target_faces;
  const double limit = opt_.max_error > 0 ? opt_.max_error * opt_.max_error : std::numeric_limits<double>::infinity();
  if (opt_.greedy) run_greedy(target, limit);
  else run_batched(target, limit);
  // Output: referenced vertices in input order, surviving faces in input order.
  const std::size_t nv = pos_.size();
  BigVec<std::uint32_t> remap(nv, kNone);
  const std::size_t nf = tri_.size() / 3;
  for (std::size_t f = 0; f < nf; ++f)
    if (face_alive_[f])
      for (int j = 0; j < 3; ++j) remap[tri_[3 * f + j]] = 0;
  Mesh out;
  std::uint32_t next = 0;
  const std::size_t n_in = input.num_vertices();
  const bool has_q = input.vertex_quality().size() == n_in, has_c = input.vertex_colors().size() == n_in;
  out.reserve_vertices(nv);
  for (std::size_t ov = 0; ov < n_in; ++ov) {  // input order
    const std::uint32_t v = inner_[ov];
    if (v == kNone || remap[v] != 0) continue;
    remap[v] = next++;
    out.add_vertex(pos_[v]);
    if (has_q) out.vertex_quality().push_back(input.vertex_quality()[ov]);
    if (has_c) out.vertex_colors().push_back(input.vertex_colors()[ov]);
  }
  out.reserve_faces(faces_alive_, 3 * faces_alive_);
  BigVec<std::uint32_t> face_at(nf);  // input face order -> internal face
  for (std::uint32_t f = 0; f < nf; ++f) face_at[face_orig_[f]] = f;
  for (std::size_t i = 0; i < nf; ++i) {
    const std::uint32_t f = face_at[i];
    if (face_alive_[f]) out.add_triangle(remap[tri_[3 * f]], remap[tri_[3 * f + 1]], remap[tri_[3 * f + 2]]);
  }

  st.output_vertices = out.num_vertices();
  st.output_faces = out.num_faces();
  st.triangulated_faces = triangulated_;
  st.collapses = collapses_;
  st.rejected_link = rej_link_;
  st.rejected_flip = rej_flip_;
  st.rejected_locked = rej_locked_;
  st.locked_vertices = locked_;
  st.max_collapse_error = std::sqrt(max_cost_);
  return out;
}

}  // namespace

Result<Mesh> simplify(const Mesh& mesh, const SimplifyOptions& options, SimplifyStats* stats) {
  const auto t0 = std::chrono::steady_clock::now();
  TESSERA_TRY(mesh.validate());
  if (mesh.num_faces() == 0) return make_error(ErrorCode::kInvalidInput, "simplify: the mesh has no faces");
  if (!(options.max_error >= 0) || !std::isfinite(options.max_error))
    return make_error(ErrorCode::kInvalidInput, "simplify: max_error must be a finite number >= 0");
  if (!(options.boundary_weight >= 0) || !std::isfinite(options.boundary_weight))
    return make_error(ErrorCode::kInvalidInput, "simplify: boundary_weight must be a finite number >= 0");
  if (mesh.num_corners() >= std::numeric_limits<std::uint32_t>::max() / 2)
    return make_error(ErrorCode::kLimit, fmt::format("simplify: {} corners exceed the 32-bit index range",
                                                     mesh.num_corners()));
  SimplifyStats st;
  st.input_vertices = mesh.num_vertices();
  st.input_faces = mesh.num_faces();
  Simplifier s(mesh, options);
  Mesh out = s.run(mesh, st);
  st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (stats) *stats = st;
  return out;
}

}  // namespace tessera
