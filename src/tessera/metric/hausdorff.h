// Surface-to-surface distance (Metro-class): sampled one-sided distances A->B and B->A, the symmetric Hausdorff
// distance, and certified bounds on each one-sided Hausdorff distance.
//
// Contract:
// - A and B are checked first (Mesh::validate: finite coordinates, indices in range); an empty A, an A or B
//   without vertices, or a B without faces is an Error{kInvalidInput}. A may be a point cloud (no faces): it is
//   sampled at its vertices, its bounds are exact (L = U = max vertex distance), and B->A is measured against
//   A's point set. More than 400 M samples per direction is an Error{kLimit} (samples are kept in memory).
// - Each direction samples the "from" mesh with sample_surface (every vertex, edges, faces; N = options.samples,
//   default 10 x its faces) and takes the exact distance of every sample to the other surface (BVH).
//   mean / rms / min are over samples, all weighted equally (as Metro and MeshLab do). max is the largest
//   distance found at any point of the "from" mesh that was evaluated: the samples and, when bounds are
//   computed, the refinement probes of the branch and bound (so then max == lower_bound, within the tolerance of
//   the true one-sided Hausdorff distance).
// - Values relative to the diagonal use A's bounding-box diagonal for both directions.
// - Bounds (options.tolerance > 0): lower_bound <= true one-sided Hausdorff distance <= upper_bound, with
//   upper - lower <= tolerance x diagonal when bounds_converged. lower_bound >= max.
// - Results are a deterministic function of the meshes, samples and seed: the samples are processed in fixed
//   blocks, so even the mean's rounding does not depend on the thread count.
// - Threads: options.threads (0 = hardware concurrency); std::thread over blocks of samples.
// Complexity: O((N_A + N_B) log F) expected plus BVH builds O(F log F); memory O(N + F).
#pragma once

#include <cstdint>
#include <vector>

#include "tessera/core/mesh.h"
#include "tessera/core/result.h"
#include "tessera/metric/bvh.h"

namespace tessera::metric {

struct MeasureOptions {
  std::uint64_t samples = 0;    // per direction; 0 = 10 x faces of the sampled mesh
  std::uint64_t seed = 1;
  unsigned threads = 0;         // 0 = std::thread::hardware_concurrency()
  double tolerance = 1e-4;      // bound gap relative to A's diagonal; <= 0 skips the bounds
  bool both_directions = true;  // false: only A->B (b_to_a stays zero)
  bool vertex_distances = false;  // fill HausdorffReport::a_vertex_distance
  double edge_share = 0.5;      // of the non-vertex samples, the fraction on edges
  std::uint64_t max_subdivisions = 4'000'000;  // bound budget per direction
};

struct DirectionReport {
  double max = 0, mean = 0, rms = 0, min = 0;
  std::uint64_t samples = 0;
  double max_rel = 0, mean_rel = 0, rms_rel = 0;  // divided by A's diagonal (0 when the diagonal is 0)
  double lower_bound = 0, upper_bound = 0;        // certified; equal to max when bounds are skipped
  bool bounds_computed = false;
  bool bounds_converged = false;
  std::uint64_t bound_subdivisions = 0;
};

struct HausdorffReport {
  DirectionReport a_to_b, b_to_a;
  double hausdorff = 0;        // max(a_to_b.max, b_to_a.max): the sampled symmetric Hausdorff distance
  double hausdorff_lower = 0;  // certified interval of the true symmetric distance
  double hausdorff_upper = 0;
  double diagonal = 0;         // of A's bounding box
  std::vector<float> a_vertex_distance;  // d(v, B) per vertex of A (when options.vertex_distances)
};

Result<HausdorffReport> measure_distance(const Mesh& a, const Mesh& b, const MeasureOptions& options = {});
// The tree measure_distance builds for a mesh it measures against: from_mesh_faces, or from_points without faces.
TriangleBvh target_bvh(const Mesh& m);
// The same as measure_distance(a, b, options), identical result, with A's tree built once by the caller
// (a_bvh = target_bvh(a)): for measuring many meshes B against one A.
Result<HausdorffReport> measure_distance(const Mesh& a, const TriangleBvh& a_bvh, const Mesh& b,
                                         const MeasureOptions& options = {});

// One direction only: from -> to, values relative to `diagonal`. `vertex_distance`, when not null, receives
// d(v, to) for every vertex of `from`. `to` must have vertices; with no faces it is treated as a point set.
Result<DirectionReport> one_sided_distance(const Mesh& from, const Mesh& to, const MeasureOptions& options,
                                           double diagonal, std::vector<float>* vertex_distance = nullptr);

}  // namespace tessera::metric
