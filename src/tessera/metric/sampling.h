// Surface sampling for distance measurement, the way Metro / vcglib do it: every vertex, evenly spaced samples
// along every edge, and area-proportional stratified samples inside every face.
//
// Contract:
// - Order of the returned points: all vertices first (point i is vertex i, so per-vertex values can be read
//   off the first num_vertices results), then the edge samples, then the face samples.
// - Total: N = options.samples (0 means 10 x the number of faces, Metro's default; for a mesh without faces N is
//   the vertex count), but never fewer than the vertex count, since every vertex is a sample. The N - V samples
//   left are split between edges (edge_share of them) and faces; both are spread in proportion to length / area
//   with the fractional remainder carried from one element to the next, so small elements are not skipped
//   systematically and the totals are exact.
// - Edges are the unique undirected sides of the (polygon) faces; edge samples are evenly spaced strictly inside
//   the edge (endpoints are vertices already). Faces are fan-triangulated; a triangle that receives k samples is
//   cut into m^2 similar triangles (m = ceil(sqrt(k))), k of those cells are chosen without repetition and one
//   uniformly random point is taken in each (stratified sampling: unbiased for area means, lower variance than
//   Monte Carlo).
// - Deterministic: the same mesh, options and seed give the same points on every machine and thread count.
// - Every point lies on the mesh (it is a convex combination of a face's corners), so the distance of any sample
//   is a valid lower bound of the one-sided Hausdorff distance.
// Precondition: mesh.validate() succeeded. Complexity: O(V + corners log corners + N) time, O(N) memory.
#pragma once

#include <cstdint>
#include <vector>

#include "tessera/core/mesh.h"
#include "tessera/core/vec.h"

namespace tessera::metric {

struct SampleOptions {
  std::uint64_t samples = 0;  // total target N; 0 = 10 x faces (vertex count for a point cloud)
  std::uint64_t seed = 1;
  double edge_share = 0.5;    // fraction of the non-vertex samples placed on edges (MeshLab's split is 1/2)
};

struct SampleSet {
  std::vector<Vec3d> points;
  std::size_t vertex_samples = 0;
  std::size_t edge_samples = 0;
  std::size_t face_samples = 0;
};

// Default N for a mesh: 10 x faces (vertex count when there are no faces).
std::uint64_t default_sample_count(const Mesh& mesh);

SampleSet sample_surface(const Mesh& mesh, const SampleOptions& options = {});

}  // namespace tessera::metric
