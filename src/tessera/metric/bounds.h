// Certified bounds on a one-sided Hausdorff distance h(A, B) = max_{p in A} d(p, B) by branch and bound over the
// triangles of A.
//
// Contract:
// - Inputs: A's fan-triangulated faces, the exact distance d(v, B) and the closest BVH triangle of every vertex
//   of A, the BVH of B, a starting lower bound (e.g. the best sampled distance: any value attained at a point
//   of A), and the absolute tolerance.
// - Output: lower <= h(A, B) <= upper. `lower` is a distance attained at a point of A (so it is the sampled
//   lower bound or better). When converged, upper - lower <= tolerance; otherwise (subdivision budget spent)
//   upper is still a valid bound, just looser.
// - Degenerate triangles of A are fine (the bounds below hold for any triangle, and subdivision terminates).
// - upper includes a relative safety margin of 1e-12 x (scale of the data) for double rounding.
// Complexity: O(F) to bound every face of A, then O(log) per subdivision with 3 BVH queries each; the number of
// subdivisions depends on how flat d(., B) is near its maximum (typically hundreds to thousands).
#pragma once

#include <cstdint>
#include <span>

#include "tessera/core/mesh.h"
#include "tessera/metric/bvh.h"

namespace tessera::metric {

struct BoundOptions {
  double tolerance = 0;                         // absolute gap target (>= 0)
  std::uint64_t max_subdivisions = 4'000'000;   // budget; upper stays valid if it runs out
  unsigned threads = 1;                         // for the initial per-face pass
};

struct BoundResult {
  double lower = 0;
  double upper = 0;
  std::uint64_t subdivisions = 0;
  bool converged = false;
};

BoundResult certify_one_sided(const Mesh& a, std::span<const double> vertex_distance,
                              std::span<const std::uint32_t> vertex_closest, const TriangleBvh& b,
                              double lower_start, const BoundOptions& options);

}  // namespace tessera::metric
