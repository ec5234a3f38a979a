// Bounding-volume hierarchy over triangles for exact point-to-surface distance.
//
// A flat array of axis-aligned boxes built top-down with a binned surface-area heuristic (16 bins on the
// longest centroid axis; Wald 2007, "On fast construction of SAH-based bounding volume hierarchies"), leaves of
// at most 4 triangles, children stored next to each other. Queries are the classic best-first descent: keep the
// best squared distance found so far, skip every box farther than it, and visit the nearer child first. The
// point-triangle distance is the Voronoi-region test of Ericson ("Real-Time Collision Detection", 2005, 5.1.5),
// in double. Departures: triangles whose area is numerically zero are flagged at build time and answered with
// the exact distance to their three segments (a segment of length zero is a point), so slivers, collapsed
// triangles and point sets (three equal corners) never divide by zero; deep trees are prevented by falling back
// to a median split below depth 48, which bounds the traversal stack; long slivers across the axes (fans around a
// high-degree vertex) are indexed by several boxes, one per slice (see slice_triangle), each leaf entry naming the
// whole triangle, so results are those of the single-box tree (ties aside) and a query skips repeated triangles
// through a small direct-mapped cache.
#include "tessera/metric/bvh.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#if defined(__SSE2__)
#include <immintrin.h>
#endif

namespace tessera::metric {

double point_segment_distance2(const Vec3d& p, const Vec3d& a, const Vec3d& b, Vec3d* closest) {
  const Vec3d ab = b - a;
  const double l2 = norm2(ab);
  double t = 0;
  if (l2 > 0) t = std::clamp(dot(p - a, ab) / l2, 0.0, 1.0);
  const Vec3d q = a + ab * t;
  if (closest) *closest = q;
  return norm2(p - q);
}

namespace {

// Ericson's closest point on a non-degenerate triangle.
inline double ericson2(const Vec3d& p, const Vec3d& a, const Vec3d& ab, const Vec3d& ac, Vec3d* closest) {
  const Vec3d ap = p - a;
  const double d1 = dot(ab, ap), d2 = dot(ac, ap);
  Vec3d q;
  if (d1 <= 0 && d2 <= 0) {
    q = a;
  } else {
    const Vec3d bp = ap - ab;
    const double d3 = dot(ab, bp), d4 = dot(ac, bp);
    if (d3 >= 0 && d4 <= d3) {
      q = a + ab;
    } else {
      const double vc = d1 * d4 - d3 * d2;
      if (vc <= 0 && d1 >= 0 && d3 <= 0) {
        q = a + ab * (d1 / (d1 - d3));
      } else {
        const Vec3d cp = ap - ac;
        const double d5 = dot(ab, cp), d6 = dot(ac, cp);
        if (d6 >= 0 && d5 <= d6) {
          q = a + ac;
        } else {
          const double vb = d5 * d2 - d1 * d6;
          if (vb <= 0 && d2 >= 0 && d6 <= 0) {
            q = a + ac * (d2 / (d2 - d6));
          } else {
            const double va = d3 * d6 - d5 * d4;
            if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
              const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
              q = a + ab + (ac - ab) * w;
            } else {
              const double denom = 1.0 / (va + vb + vc);
              q = a + ab * (vb * denom) + ac * (vc * denom);
            }
          }
        }
      }
    }
  }
  if (closest) *closest = q;
  return norm2(p - q);
}

inline bool is_degenerate(const Vec3d& ab, const Vec3d& ac) {
  const double c2 = norm2(cross(ab, ac));
  return !(c2 > 1e-20 * norm2(ab) * norm2(ac));  // also true for zero-length edges
}

inline double degenerate2(const Vec3d& p, const Vec3d& a, const Vec3d& b, const Vec3d& c, Vec3d* closest) {
  Vec3d q0, q1, q2;
  const double d0 = point_segment_distance2(p, a, b, &q0);
  const double d1 = point_segment_distance2(p, b, c, &q1);
  const double d2 = point_segment_distance2(p, c, a, &q2);
  double d = d0;
  Vec3d q = q0;
  if (d1 < d) d = d1, q = q1;
  if (d2 < d) d = d2, q = q2;
  if (closest) *closest = q;
  return d;
}

struct Box {
  float lo[3] = {std::numeric_limits<float>::max(), std::numeric_limits<float>::max(),
                 std::numeric_limits<float>::max()};
  float hi[3] = {-std::numeric_limits<float>::max(), -std::numeric_limits<float>::max(),
                 -std::numeric_limits<float>::max()};
  void grow(const Box& b) {
    for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], b.lo[k]), hi[k] = std::max(hi[k], b.hi[k]);
  }
  void grow(float x, float y, float z) {
    lo[0] = std::min(lo[0], x), hi[0] = std::max(hi[0], x);
    lo[1] = std::min(lo[1], y), hi[1] = std::max(hi[1], y);
    lo[2] = std::min(lo[2], z), hi[2] = std::max(hi[2], z);
  }
  double half_area() const {
    if (lo[0] > hi[0]) return 0;
    const double dx = hi[0] - lo[0], dy = hi[1] - lo[1], dz = hi[2] - lo[2];
    return dx * dy + dy * dz + dz * dx;
  }
};

}  // namespace

double point_triangle_distance2(const Vec3d& p, const Vec3d& a, const Vec3d& b, const Vec3d& c, Vec3d* closest) {
  const Vec3d ab = b - a, ac = c - a;
  if (is_degenerate(ab, ac)) return degenerate2(p, a, b, c, closest);
  return ericson2(p, a, ab, ac, closest);
}

double TriangleBvh::tri_distance2(const Tri& t, const Vec3d& p) const {
  if (t.degenerate) return degenerate2(p, t.a, t.a + t.ab, t.a + t.ac, nullptr);
  return ericson2(p, t.a, t.ab, t.ac, nullptr);
}

double TriangleBvh::distance2_to(std::uint32_t t, const Vec3d& p) const { return tri_distance2(tris_[t], p); }

void TriangleBvh::triangle(std::uint32_t t, Vec3d& a, Vec3d& b, Vec3d& c) const {
  a = tris_[t].a;
  b = tris_[t].a + tris_[t].ab;
  c = tris_[t].a + tris_[t].ac;
}

TriangleBvh TriangleBvh::from_mesh_faces(const Mesh& mesh) {
  std::vector<Tri> tris;
  std::size_t count = 0;
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) count += mesh.face_degree(FaceId(static_cast<std::uint32_t>(f))) - 2;
  tris.reserve(count);
  const auto pos = mesh.positions();
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    const auto vs = mesh.face(FaceId(static_cast<std::uint32_t>(f)));
    const Vec3d a(pos[vs[0].value]);
    for (std::size_t k = 1; k + 1 < vs.size(); ++k) {
      const Vec3d b(pos[vs[k].value]), c(pos[vs[k + 1].value]);
      Tri t{a, b - a, c - a, Vec3d(), static_cast<std::uint32_t>(f), false};
      t.degenerate = is_degenerate(t.ab, t.ac);
      if (!t.degenerate) {
        const Vec3d n = cross(t.ab, t.ac);
        t.n = n / norm(n);
      }
      tris.push_back(t);
    }
  }
  TriangleBvh bvh;
  bvh.build(std::move(tris));
  return bvh;
}

TriangleBvh TriangleBvh::from_points(const Mesh& mesh) {
  std::vector<Tri> tris;
  tris.reserve(mesh.num_vertices());
  const auto pos = mesh.positions();
  for (std::size_t v = 0; v < pos.size(); ++v)
    tris.push_back(Tri{Vec3d(pos[v]), Vec3d(), Vec3d(), Vec3d(), static_cast<std::uint32_t>(v), true});
  TriangleBvh bvh;
  bvh.build(std::move(tris));
  return bvh;
}

namespace {

// Float box around a double point set, rounded outward.
inline void grow_outward(Box& bx, const Vec3d& q, double margin) {
  for (int k = 0; k < 3; ++k) {
    const double xl = q[k] - margin, xh = q[k] + margin;
    float lo = static_cast<float>(xl), hi = static_cast<float>(xh);
    if (lo > xl) lo = std::nextafter(lo, -std::numeric_limits<float>::infinity());
    if (hi < xh) hi = std::nextafter(hi, std::numeric_limits<float>::infinity());
    bx.lo[k] = std::min(bx.lo[k], lo);
    bx.hi[k] = std::max(bx.hi[k], hi);
  }
}

inline double box_half_area(const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  double d[3];
  for (int k = 0; k < 3; ++k) d[k] = std::max({a[k], b[k], c[k]}) - std::min({a[k], b[k], c[k]});
  return d[0] * d[1] + d[1] * d[2] + d[2] * d[0];
}

// Sliver splitting (in the spirit of early split clipping, Ernst and Greiner 2007, and the edge volume heuristic,
// Dammertz and Keller 2008): a triangle whose box is much larger than the triangle itself (a long thin sliver
// across the axes) is cut by lines parallel to its shortest edge into k slices of equal length, and each slice gets
// its own box referencing the same triangle. Slices only shape the boxes; queries still test the whole triangle, so
// distances are unchanged. kSliverRatio: box half-area over triangle area above which a triangle is sliced (an
// axis-aligned right triangle has 2, a well-shaped triangle in a generic orientation below ~8); a slice's ratio is
// about the triangle's over k.
constexpr double kSliverRatio = 16;
constexpr int kMaxSlices = 64;

inline double sliver_ratio(const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  const double area = 0.5 * norm(cross(b - a, c - a));
  const double h = box_half_area(a, b, c);
  return h > kSliverRatio * area ? h / area : 0;  // 0: not a sliver (also for NaN)
}

inline int slice_count(double ratio, int max_slices) {
  if (!(ratio > 0)) return 1;
  return static_cast<int>(std::clamp(std::ceil(ratio / kSliverRatio), 1.0, static_cast<double>(max_slices)));
}

// Calls emit(p, q, r, s) for the corners of each of the k slices of triangle (a, b, c).
template <class Emit>
void slice_triangle(const Vec3d& a, const Vec3d& b, const Vec3d& c, int k, Emit&& emit) {
  // Apex: the corner opposite the shortest edge.
  const double lab = norm2(b - a), lbc = norm2(c - b), lca = norm2(a - c);
  Vec3d o = a, u = b, v = c;
  if (lca <= lab && lca <= lbc) o = b, u = c, v = a;
  else if (lab <= lbc && lab <= lca) o = c, u = a, v = b;
  const Vec3d du = u - o, dv = v - o;
  for (int j = 0; j < k; ++j) {
    const double t0 = static_cast<double>(j) / k, t1 = static_cast<double>(j + 1) / k;
    emit(o + du * t0, o + dv * t0, j + 1 == k ? u : o + du * t1, j + 1 == k ? v : o + dv * t1);
  }
}

}  // namespace

void TriangleBvh::build(std::vector<Tri> tris) {
  nodes_.clear();
  tris_.clear();
  refs_.clear();
  has_duplicates_ = false;
  const std::size_t ntris = tris.size();
  if (ntris == 0) return;
  // Per-triangle boxes (exact: corners are float values) and sliver ratios.
  std::vector<Box> tri_box(ntris);
  std::vector<double> ratio(ntris, 0);
  std::size_t slivers = 0;
  for (std::size_t i = 0; i < ntris; ++i) {
    const Vec3d a = tris[i].a, b = tris[i].a + tris[i].ab, c = tris[i].a + tris[i].ac;
    for (const Vec3d* q : {&a, &b, &c}) grow_outward(tri_box[i], *q, 0);
    if (!tris[i].degenerate) ratio[i] = sliver_ratio(a, b, c);
    slivers += ratio[i] > 0;
  }
  // Items: one box per triangle, or per slice of a sliver; the slice cap is lowered until the items fit in the
  // budget (4 boxes per triangle on average: more slices speed up queries, but a progressive encode rebuilds the
  // BVH of the full mesh for every LOD, and on the 40k-face double cone 16 per triangle was slower overall).
  std::vector<Box> boxes;
  std::vector<std::uint32_t> item_tri;
  const std::size_t budget = 4 * ntris;
  int max_slices = slivers > 0 ? kMaxSlices : 1;
  for (; max_slices > 1; max_slices /= 2) {
    std::size_t items = 0;
    for (std::size_t i = 0; i < ntris; ++i) items += static_cast<std::size_t>(slice_count(ratio[i], max_slices));
    if (items <= budget) break;
  }
  if (max_slices <= 1) {
    boxes = tri_box;
    item_tri.resize(ntris);
    for (std::size_t i = 0; i < ntris; ++i) item_tri[i] = static_cast<std::uint32_t>(i);
  } else {
    for (std::size_t i = 0; i < ntris; ++i) {
      const auto id = static_cast<std::uint32_t>(i);
      const int k = slice_count(ratio[i], max_slices);
      if (k <= 1) {
        boxes.push_back(tri_box[i]);
        item_tri.push_back(id);
        continue;
      }
      const Tri& t = tris[i];
      const Vec3d a = t.a, b = t.a + t.ab, c = t.a + t.ac;
      // Slice corners are rounded: widen their boxes by far more than that rounding (2^-40 of the largest
      // coordinate) and clip to the triangle's exact box, so the slices' boxes still cover the triangle.
      const double scale = std::max({std::abs(a.x), std::abs(a.y), std::abs(a.z), std::abs(b.x), std::abs(b.y),
                                     std::abs(b.z), std::abs(c.x), std::abs(c.y), std::abs(c.z)});
      const double margin = scale * 0x1p-40;
      slice_triangle(a, b, c, k, [&](const Vec3d& p0, const Vec3d& p1, const Vec3d& p2, const Vec3d& p3) {
        Box bx;
        for (const Vec3d* q : {&p0, &p1, &p2, &p3}) grow_outward(bx, *q, margin);
        for (int d = 0; d < 3; ++d)
          bx.lo[d] = std::max(bx.lo[d], tri_box[i].lo[d]), bx.hi[d] = std::min(bx.hi[d], tri_box[i].hi[d]);
        boxes.push_back(bx);
        item_tri.push_back(id);
      });
    }
    has_duplicates_ = item_tri.size() > ntris;
  }
  const std::size_t n = boxes.size();
  std::vector<std::array<float, 3>> cent(n);
  for (std::size_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) cent[i][k] = 0.5f * (boxes[i].lo[k] + boxes[i].hi[k]);
  std::vector<std::uint32_t> idx(n);
  for (std::size_t i = 0; i < n; ++i) idx[i] = static_cast<std::uint32_t>(i);

  nodes_.reserve(2 * n / 2 + 2);
  nodes_.push_back(Node{});
  struct Work {
    std::uint32_t node, begin, end, depth;
  };
  std::vector<Work> stack;
  stack.push_back({0, 0, static_cast<std::uint32_t>(n), 0});
  constexpr int kBins = 16;
  constexpr std::uint32_t kLeaf = 4;
  while (!stack.empty()) {
    const Work w = stack.back();
    stack.pop_back();
    Box bounds, cb;
    for (std::uint32_t i = w.begin; i < w.end; ++i) {
      bounds.grow(boxes[idx[i]]);
      cb.grow(cent[idx[i]][0], cent[idx[i]][1], cent[idx[i]][2]);
    }
    Node& node = nodes_[w.node];
    std::copy(bounds.lo, bounds.lo + 3, node.lo);
    std::copy(bounds.hi, bounds.hi + 3, node.hi);
    const std::uint32_t count = w.end - w.begin;
    if (count <= kLeaf) {
      node.first = w.begin;
      node.count = count;
      continue;
    }
    int axis = 0;
    for (int k = 1; k < 3; ++k)
      if (cb.hi[k] - cb.lo[k] > cb.hi[axis] - cb.lo[axis]) axis = k;
    const float extent = cb.hi[axis] - cb.lo[axis];
    std::uint32_t mid = w.begin + count / 2;
    bool use_median = !(extent > 0) || w.depth >= 48;
    if (!use_median) {
      std::array<Box, kBins> bin_box;
      std::array<std::uint32_t, kBins> bin_count{};
      const float scale = kBins / extent;
      auto bin_of = [&](std::uint32_t t) {
        int b = static_cast<int>((cent[t][axis] - cb.lo[axis]) * scale);
        return std::clamp(b, 0, kBins - 1);
      };
      for (std::uint32_t i = w.begin; i < w.end; ++i) {
        const int b = bin_of(idx[i]);
        ++bin_count[b];
        bin_box[b].grow(boxes[idx[i]]);
      }
      std::array<double, kBins> right_cost{};
      Box acc;
      std::uint32_t acc_n = 0;
      for (int b = kBins - 1; b > 0; --b) {
        acc.grow(bin_box[b]);
        acc_n += bin_count[b];
        right_cost[b] = acc.half_area() * acc_n;
      }
      Box left;
      std::uint32_t left_n = 0;
      double best = std::numeric_limits<double>::infinity();
      int best_split = -1;
      for (int b = 1; b < kBins; ++b) {
        left.grow(bin_box[b - 1]);
        left_n += bin_count[b - 1];
        if (left_n == 0 || left_n == count) continue;
        const double cost = left.half_area() * left_n + right_cost[b];
        if (cost < best) best = cost, best_split = b;
      }
      if (best_split < 0) {
        use_median = true;
      } else {
        auto it = std::partition(idx.begin() + w.begin, idx.begin() + w.end,
                                 [&](std::uint32_t t) { return bin_of(t) < best_split; });
        mid = static_cast<std::uint32_t>(it - idx.begin());
      }
    }
    if (use_median) {
      mid = w.begin + count / 2;
      std::nth_element(idx.begin() + w.begin, idx.begin() + mid, idx.begin() + w.end,
                       [&](std::uint32_t x, std::uint32_t y) { return cent[x][axis] < cent[y][axis]; });
    }
    const auto left_child = static_cast<std::uint32_t>(nodes_.size());
    nodes_[w.node].first = left_child;  // `node` may dangle after push_back
    nodes_[w.node].count = 0;
    nodes_.push_back(Node{});
    nodes_.push_back(Node{});
    stack.push_back({left_child + 1, mid, w.end, w.depth + 1});
    stack.push_back({left_child, w.begin, mid, w.depth + 1});
  }
  // Triangles in order of first appearance in the leaves (without slivers: the leaf order, refs_ the identity).
  std::vector<std::uint32_t> slot(ntris, kNoHint);
  tris_.reserve(ntris);
  refs_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t t = item_tri[idx[i]];
    if (slot[t] == kNoHint) {
      slot[t] = static_cast<std::uint32_t>(tris_.size());
      tris_.push_back(tris[t]);
    }
    refs_[i] = slot[t];
  }
  pack();
}

void TriangleBvh::pack() {
  packed_.clear();
  if (nodes_.empty()) return;
  auto half_area = [](const Node& n) {
    const double dx = n.hi[0] - n.lo[0], dy = n.hi[1] - n.lo[1], dz = n.hi[2] - n.lo[2];
    return dx * dy + dy * dz + dz * dx;
  };
  // Outward margin for float box tests: covers rounding the query to float and the float subtractions.
  auto down = [](float x) { return x - (std::abs(x) * 4e-7f + 1e-30f); };
  auto up = [](float x) { return x + (std::abs(x) * 4e-7f + 1e-30f); };
  // Collapse the binary tree: each wide node takes up to 4 descendants (opening the largest inner child first).
  std::vector<std::uint32_t> queue{0};  // binary node of each packed node
  packed_.push_back(PackedNode{});
  for (std::size_t qi = 0; qi < queue.size(); ++qi) {
    std::uint32_t kids[4];
    int nk = 0;
    const Node& root = nodes_[queue[qi]];
    if (root.count > 0) {
      kids[nk++] = queue[qi];  // a tree that is a single leaf
    } else {
      kids[nk++] = root.first;
      kids[nk++] = root.first + 1;
      while (nk < 4) {
        int open = -1;
        double best_area = -1;
        for (int k = 0; k < nk; ++k)
          if (nodes_[kids[k]].count == 0 && half_area(nodes_[kids[k]]) > best_area)
            best_area = half_area(nodes_[kids[k]]), open = k;
        if (open < 0) break;
        const std::uint32_t first = nodes_[kids[open]].first;
        kids[open] = first;
        kids[nk++] = first + 1;
      }
    }
    for (int c = 0; c < 4; ++c) {
      PackedNode& pn = packed_[qi];
      if (c >= nk) {
        for (int k = 0; k < 3; ++k) {
          pn.lo[k][c] = std::numeric_limits<float>::infinity();
          pn.hi[k][c] = -std::numeric_limits<float>::infinity();
        }
        pn.ref[c] = kNoHint;
        pn.count[c] = 0;
        continue;
      }
      const Node child = nodes_[kids[c]];
      for (int k = 0; k < 3; ++k) {
        pn.lo[k][c] = down(child.lo[k]);
        pn.hi[k][c] = up(child.hi[k]);
      }
      pn.count[c] = child.count;
      if (child.count > 0) {
        pn.ref[c] = child.first;
      } else {
        pn.ref[c] = static_cast<std::uint32_t>(packed_.size());
        queue.push_back(kids[c]);
        packed_.push_back(PackedNode{});  // may reallocate: pn is not used after this
      }
    }
  }
  nodes_.clear();
  nodes_.shrink_to_fit();
}

ClosestHit TriangleBvh::closest(const Vec3d& p, std::uint32_t hint) const {
  ClosestHit best{std::numeric_limits<double>::infinity(), 0};
  if (hint < tris_.size()) {
    best.distance2 = tri_distance2(tris_[hint], p);
    best.triangle = hint;
  }
  // Boxes are tested in float against a slightly inflated best distance (boxes carry an outward margin, see
  // pack()), so a box is skipped only when it is certainly farther than the best triangle so far.
  auto inflate = [](double d2) {
    return d2 >= static_cast<double>(std::numeric_limits<float>::max()) ? std::numeric_limits<float>::infinity()
                                                                         : static_cast<float>(d2 * (1 + 1e-5));
  };
  float bestf = inflate(best.distance2);
  const float px = static_cast<float>(p.x), py = static_cast<float>(p.y), pz = static_cast<float>(p.z);
  struct Entry {
    std::uint32_t ref, count;
    float d2;
  };
  constexpr std::uint32_t kTested = 64;
  std::uint32_t tested[kTested];
  if (has_duplicates_) std::fill(tested, tested + kTested, kNoHint);
  Entry stack[256];
  int top = 0;
  stack[top++] = {0, 0, 0.0f};
  while (top > 0) {
    const Entry e = stack[--top];
    if (e.d2 > bestf) continue;
    if (e.count > 0) {
      for (std::uint32_t r = e.ref; r < e.ref + e.count; ++r) {
        const std::uint32_t i = refs_[r];
        if (has_duplicates_) {
          // A split sliver is reached through several boxes: a direct-mapped cache of the triangles already
          // tested skips most repeats (a repeat that slips through only costs time, never changes the result).
          std::uint32_t& seen = tested[i & (kTested - 1)];
          if (seen == i) continue;
          seen = i;
        }
        const Tri& t = tris_[i];
        // The plane distance is a lower bound: a cheap rejection (with a margin far above double rounding, so
        // the result is bit-identical to testing every triangle).
        const double h = dot(t.n, p - t.a);
        if (h * h > best.distance2 * (1 + 1e-12)) continue;
        const double d2 = tri_distance2(t, p);
        if (d2 < best.distance2) {
          best = {d2, i};
          bestf = inflate(d2);
        }
      }
      continue;
    }
    const PackedNode& node = packed_[e.ref];
    float d[4];
#if defined(__SSE2__)
    {
      const __m128 zero = _mm_setzero_ps();
      const __m128 vx = _mm_set1_ps(px), vy = _mm_set1_ps(py), vz = _mm_set1_ps(pz);
      const __m128 ex = _mm_max_ps(_mm_max_ps(_mm_sub_ps(_mm_load_ps(node.lo[0]), vx),
                                              _mm_sub_ps(vx, _mm_load_ps(node.hi[0]))), zero);
      const __m128 ey = _mm_max_ps(_mm_max_ps(_mm_sub_ps(_mm_load_ps(node.lo[1]), vy),
                                              _mm_sub_ps(vy, _mm_load_ps(node.hi[1]))), zero);
      const __m128 ez = _mm_max_ps(_mm_max_ps(_mm_sub_ps(_mm_load_ps(node.lo[2]), vz),
                                              _mm_sub_ps(vz, _mm_load_ps(node.hi[2]))), zero);
      _mm_storeu_ps(d, _mm_add_ps(_mm_add_ps(_mm_mul_ps(ex, ex), _mm_mul_ps(ey, ey)), _mm_mul_ps(ez, ez)));
    }
#else
    for (int c = 0; c < 4; ++c) {
      const float ex = std::max(std::max(node.lo[0][c] - px, px - node.hi[0][c]), 0.0f);
      const float ey = std::max(std::max(node.lo[1][c] - py, py - node.hi[1][c]), 0.0f);
      const float ez = std::max(std::max(node.lo[2][c] - pz, pz - node.hi[2][c]), 0.0f);
      d[c] = ex * ex + ey * ey + ez * ez;
    }
#endif
    // Children within reach, pushed farthest first so that the nearest is visited next.
    Entry kids[4];
    int nk = 0;
    for (int c = 0; c < 4; ++c) {
      if (!(d[c] <= bestf) || node.ref[c] == kNoHint) continue;
      Entry k{node.ref[c], node.count[c], d[c]};
      int j = nk++;
      while (j > 0 && kids[j - 1].d2 < k.d2) {
        kids[j] = kids[j - 1];
        --j;
      }
      kids[j] = k;
    }
    for (int k = 0; k < nk; ++k) stack[top++] = kids[k];
  }
  return best;
}

}  // namespace tessera::metric
