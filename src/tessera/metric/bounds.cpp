// Certified one-sided Hausdorff bounds by branch and bound over the triangles of A.
//
// f(p) = d(p, B) is 1-Lipschitz, and for any fixed triangle t of B the function p -> d(p, t) is convex, so over
// a triangle T = (v0, v1, v2) of A with known f(v_i) and closest triangles t_i:
//   max_T f <= min_{t in {t0, t1, t2}} max_i d(v_i, t)          (convexity: a convex function peaks at a vertex)
//   max_T f <= min_i ( f(v_i) + max_j |v_j - v_i| )              (Lipschitz)
// and max_i f(v_i) is a lower bound. The first bound is the "shared closest triangle" idea of Zheng, Sun, Xu,
// Wang, Chen & Sheng ("Economic upper bound estimation in Hausdorff distance computation for triangle meshes",
// CGF 2022): it is exact when the three corners project onto the same triangle of B, which is the common case,
// so almost every face of A is settled with 9 point-triangle distances. The faces whose upper bound still exceeds
// the global lower bound L by more than the tolerance go into a max-heap on their upper bound (as in Tang, Lee,
// Kim, "Interactive Hausdorff distance computation for general polygonal models", SIGGRAPH 2009); the top is
// split 1:4 at edge midpoints, the midpoints are measured exactly (raising L), and the four children are
// re-bounded. Stop when top - L <= tolerance. Departures from the papers: no per-triangle clipping of B (the
// convex bound uses the corners' own closest triangles only), and the Lipschitz bound guarantees termination for
// degenerate triangles and for maxima on the medial ridges where the convex bound is loose.
#include "tessera/metric/bounds.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>
#include <thread>
#include <vector>

namespace tessera::metric {

namespace {

struct BbTri {
  Vec3d v[3];
  double d[3];
  std::uint32_t t[3];
  std::uint32_t extra;  // closest triangle of a point inside (the centroid of the original face)
  double upper;
};

struct ByUpper {
  bool operator()(const BbTri& x, const BbTri& y) const { return x.upper < y.upper; }
};

double upper_bound(const BbTri& tri, const TriangleBvh& b) {
  double conv = std::numeric_limits<double>::infinity();
  for (int c = 0; c < 4; ++c) {
    const std::uint32_t cand = c < 3 ? tri.t[c] : tri.extra;
    bool seen = false;
    for (int e = 0; e < c; ++e) seen = seen || tri.t[e] == cand;
    if (seen) continue;
    double m = 0;
    for (int j = 0; j < 3 && m < conv; ++j) {
      const double dj = tri.t[j] == cand ? tri.d[j] : std::sqrt(b.distance2_to(cand, tri.v[j]));
      m = std::max(m, dj);
    }
    conv = std::min(conv, m);
  }
  double lip = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 3; ++i) {
    double r = 0;
    for (int j = 0; j < 3; ++j) r = std::max(r, norm(tri.v[j] - tri.v[i]));
    lip = std::min(lip, tri.d[i] + r);
  }
  return std::min(conv, lip);
}

}  // namespace

BoundResult certify_one_sided(const Mesh& a, std::span<const double> vertex_distance,
                              std::span<const std::uint32_t> vertex_closest, const TriangleBvh& b,
                              double lower_start, const BoundOptions& options) {
  BoundResult res;
  const auto pos = a.positions();
  double lower = lower_start;
  for (double d : vertex_distance) lower = std::max(lower, d);
  const Box3 box = a.bounding_box();
  const double scale = box.empty ? 0.0 : std::max(norm(Vec3d(box.min)), norm(Vec3d(box.max))) + lower;
  const double margin = 1e-12 * scale;
  // Aim a little inside the requested gap so that the rounding margin added to `upper` keeps U - L <= tolerance.
  const double tol = std::max(options.tolerance - 2 * margin, 0.0);

  // Fan triangles of A as (face, k) pairs, bounded in parallel.
  std::vector<std::uint32_t> tri_face;
  std::vector<std::uint32_t> tri_k;
  for (std::size_t f = 0; f < a.num_faces(); ++f) {
    const std::uint32_t deg = a.face_degree(FaceId(static_cast<std::uint32_t>(f)));
    for (std::uint32_t k = 1; k + 1 < deg; ++k) {
      tri_face.push_back(static_cast<std::uint32_t>(f));
      tri_k.push_back(k);
    }
  }
  auto make = [&](std::size_t i) {
    const auto vs = a.face(FaceId(tri_face[i]));
    const VertexId ids[3] = {vs[0], vs[tri_k[i]], vs[tri_k[i] + 1]};
    BbTri t;
    for (int j = 0; j < 3; ++j) {
      t.v[j] = Vec3d(pos[ids[j].value]);
      t.d[j] = vertex_distance[ids[j].value];
      t.t[j] = vertex_closest[ids[j].value];
    }
    const Vec3d centroid = (t.v[0] + t.v[1] + t.v[2]) / 3.0;
    const ClosestHit h = b.closest(centroid, t.t[0]);
    t.extra = h.triangle;
    t.upper = std::max(upper_bound(t, b), std::sqrt(h.distance2));  // (the max keeps upper >= that sample)
    return t;
  };
  const std::size_t nt = tri_face.size();
  std::vector<BbTri> initial(nt);
  const unsigned threads = std::max(1u, std::min<unsigned>(options.threads, static_cast<unsigned>(nt / 4096 + 1)));
  {
    std::vector<std::thread> pool;
    for (unsigned w = 0; w < threads; ++w) {
      pool.emplace_back([&, w] {
        for (std::size_t i = w; i < nt; i += threads) initial[i] = make(i);
      });
    }
    for (auto& th : pool) th.join();
  }
  double settled = lower;  // max upper bound of the triangles already settled
  std::priority_queue<BbTri, std::vector<BbTri>, ByUpper> heap;
  for (const BbTri& t : initial) {
    // The centroids are points of A: their distances raise the lower bound.
    lower = std::max(lower, std::sqrt(b.distance2_to(t.extra, (t.v[0] + t.v[1] + t.v[2]) / 3.0)));
  }
  for (const BbTri& t : initial) {
    if (t.upper <= lower + tol) settled = std::max(settled, t.upper);
    else heap.push(t);
  }
  initial.clear();
  initial.shrink_to_fit();

  // Refinement in batches: the top `kBatch` triangles are split at once, their midpoints measured in parallel,
  // then the children are bounded against the updated L and pushed back. The batch content depends only on the
  // heap, so the result does not depend on the thread count.
  constexpr std::size_t kBatch = 256;
  std::vector<BbTri> batch;
  std::vector<BbTri> kids;
  batch.reserve(kBatch);
  kids.resize(4 * kBatch);
  auto split = [&](std::size_t i) {
    const BbTri& t = batch[i];
    Vec3d m[3];
    double md[3];
    std::uint32_t mt[3];
    for (int e = 0; e < 3; ++e) {
      const int a0 = e, a1 = (e + 1) % 3;
      m[e] = (t.v[a0] + t.v[a1]) * 0.5;
      const ClosestHit h = b.closest(m[e], t.d[a0] <= t.d[a1] ? t.t[a0] : t.t[a1]);
      md[e] = std::sqrt(h.distance2);
      mt[e] = h.triangle;
    }
    BbTri* k = &kids[4 * i];
    k[0] = {{t.v[0], m[0], m[2]}, {t.d[0], md[0], md[2]}, {t.t[0], mt[0], mt[2]}, t.extra, 0};
    k[1] = {{m[0], t.v[1], m[1]}, {md[0], t.d[1], md[1]}, {mt[0], t.t[1], mt[1]}, t.extra, 0};
    k[2] = {{m[2], m[1], t.v[2]}, {md[2], md[1], t.d[2]}, {mt[2], mt[1], t.t[2]}, t.extra, 0};
    k[3] = {{m[0], m[1], m[2]}, {md[0], md[1], md[2]}, {mt[0], mt[1], mt[2]}, t.extra, 0};
    // A child's bound can only be tighter than its parent's, which already holds over the child.
    for (int c = 0; c < 4; ++c) k[c].upper = std::min(upper_bound(k[c], b), t.upper);
  };
  const unsigned bb_threads = std::max(1u, options.threads);
  while (!heap.empty() && heap.top().upper > lower + tol && res.subdivisions < options.max_subdivisions) {
    batch.clear();
    while (!heap.empty() && heap.top().upper > lower + tol && batch.size() < kBatch &&
           res.subdivisions < options.max_subdivisions) {
      batch.push_back(heap.top());
      heap.pop();
      ++res.subdivisions;
    }
    const std::size_t nb = batch.size();
    const unsigned nt_b = nb >= 64 ? std::min<unsigned>(bb_threads, static_cast<unsigned>(nb / 32)) : 1u;
    if (nt_b <= 1) {
      for (std::size_t i = 0; i < nb; ++i) split(i);
    } else {
      std::vector<std::thread> pool;
      for (unsigned w = 1; w < nt_b; ++w)
        pool.emplace_back([&, w] {
          for (std::size_t i = w; i < nb; i += nt_b) split(i);
        });
      for (std::size_t i = 0; i < nb; i += nt_b) split(i);
      for (auto& th : pool) th.join();
    }
    for (std::size_t i = 0; i < 4 * nb; ++i)
      for (int j = 0; j < 3; ++j) lower = std::max(lower, kids[i].d[j]);  // midpoints are points of A
    for (std::size_t i = 0; i < 4 * nb; ++i) {
      if (kids[i].upper <= lower + tol) settled = std::max(settled, kids[i].upper);
      else heap.push(kids[i]);
    }
  }
  res.converged = heap.empty() || heap.top().upper <= lower + tol;
  double upper = std::max(settled, lower);
  if (!heap.empty()) upper = std::max(upper, heap.top().upper);
  res.lower = lower;
  res.upper = upper + margin;
  return res;
}

}  // namespace tessera::metric
