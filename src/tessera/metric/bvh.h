// TriangleBvh: exact closest-point queries from a point to a set of triangles (a mesh surface or a point set).
//
// Contract:
// - Built from a Mesh whose faces are triangulated by fan (face f with k corners gives k-2 triangles, so quads
//   and n-gons are measured against that triangulation), or from bare points (each point is a degenerate
//   triangle), so "distance to a point cloud" uses the same code.
// - Every triangle is kept, including degenerate (zero-area) ones: those are answered with the exact distance to
//   their segments/points, never a division by zero.
// - Distances are exact up to double rounding (vertices are read from float and kept in double).
// - Precondition: positions are finite and indices in range (Mesh::validate()); measure_distance checks that.
// Complexity: build O(T log T) (binned SAH, T triangles); memory ~120 bytes per triangle, plus ~40 bytes per extra
// box of a long sliver (a triangle whose box is much larger than its area is indexed by up to 64 boxes, at most
// 4 T boxes in all). A query visits the nodes whose box is closer than the best distance found so far, nearest child first; with a good starting
// guess (the closest triangle of a nearby point, see `hint`) that is typically a few dozen triangles.
// Thread safety: queries are const and may run concurrently.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "tessera/core/mesh.h"
#include "tessera/core/vec.h"

namespace tessera::metric {

// Squared distance from p to triangle (a, b, c) and the closest point's barycentric-free position.
// Handles degenerate triangles (collinear or coincident vertices) through segment/point distance.
double point_triangle_distance2(const Vec3d& p, const Vec3d& a, const Vec3d& b, const Vec3d& c,
                                Vec3d* closest = nullptr);
// Squared distance from p to the segment [a, b] (a == b allowed).
double point_segment_distance2(const Vec3d& p, const Vec3d& a, const Vec3d& b, Vec3d* closest = nullptr);

struct ClosestHit {
  double distance2 = 0;          // squared distance to the closest triangle
  std::uint32_t triangle = 0;    // BVH triangle index (see source_face())
};

class TriangleBvh {
 public:
  static constexpr std::uint32_t kNoHint = 0xffffffffu;

  TriangleBvh() = default;
  // Triangles of `mesh` (fan-triangulated faces). A mesh without faces gives an empty BVH.
  static TriangleBvh from_mesh_faces(const Mesh& mesh);
  // One degenerate triangle per vertex of `mesh` (distance to the point set).
  static TriangleBvh from_points(const Mesh& mesh);

  bool empty() const { return tris_.empty(); }
  std::size_t num_triangles() const { return tris_.size(); }
  // Face of the source mesh that triangle t came from (the vertex id for from_points()).
  std::uint32_t source_face(std::uint32_t t) const { return tris_[t].face; }
  // Corner positions of triangle t.
  void triangle(std::uint32_t t, Vec3d& a, Vec3d& b, Vec3d& c) const;
  // Squared distance from p to triangle t.
  double distance2_to(std::uint32_t t, const Vec3d& p) const;

  // Closest triangle to p. `hint` is a triangle believed close to p (e.g. the answer for the previous sample),
  // used to start with a small search radius; any value is allowed. Precondition: !empty().
  ClosestHit closest(const Vec3d& p, std::uint32_t hint = kNoHint) const;

 private:
  struct Node {
    float lo[3], hi[3];
    std::uint32_t first;  // leaf: first entry of refs_; inner: index of the left child (right = first + 1)
    std::uint32_t count;  // > 0 for a leaf
  };
  // Query layout: a 4-wide node holds the boxes of its (up to) four children as structure-of-arrays floats,
  // slightly enlarged so that a float box test never rejects a box closer than the best distance.
  struct alignas(64) PackedNode {
    float lo[3][4], hi[3][4];  // [axis][child]
    std::uint32_t ref[4];      // count > 0: first entry of refs_; count == 0: packed node index; kNoHint: no child
    std::uint32_t count[4];
  };
  struct Tri {
    Vec3d a, ab, ac;      // a, b - a, c - a
    Vec3d n;              // unit normal (zero when degenerate): |n.(p - a)| is a lower bound of the distance
    std::uint32_t face;   // source face (or vertex)
    bool degenerate;      // zero (or numerically zero) area: use segment distances
  };
  void build(std::vector<Tri> tris);
  void pack();
  double tri_distance2(const Tri& t, const Vec3d& p) const;

  std::vector<Node> nodes_;  // build layout (binary tree, children adjacent)
  std::vector<PackedNode> packed_;
  std::vector<Tri> tris_;
  std::vector<std::uint32_t> refs_;  // leaf entries -> triangle; a split sliver appears several times
  bool has_duplicates_ = false;      // some triangle is referenced by more than one leaf entry
};

}  // namespace tessera::metric
