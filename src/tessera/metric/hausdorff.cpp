// Sampled one-sided / symmetric surface distance with certified bounds (the Metro measurement).
//
// Metro (Cignoni, Rocchini, Scopigno, CGF 1998) samples surface A and takes for every sample the distance to
// surface B; the maximum over samples estimates the one-sided Hausdorff distance from below, and mean / RMS
// estimate the L1 / L2 surface deviation. Here the samples come from sample_surface (vertices, edges, stratified
// faces), each distance is exact (BVH over B, Ericson's closest point in double), and the work is split into
// fixed blocks of 4096 consecutive samples handed to std::threads through an atomic counter. Inside a block the
// closest triangle of the previous sample seeds the next query (samples are generated face by face, so they are
// spatially coherent), which typically cuts the traversal to a few boxes. Block partial sums are combined in
// block order, so the result does not depend on the thread count. Departure from Metro/MeshLab: a certified
// upper bound is added by branch and bound (bounds.cpp), and no sample is ever dropped (MeshLab ignores samples
// farther than its MaxDist parameter).
#include "tessera/metric/hausdorff.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <thread>

#include <fmt/format.h>

#include "tessera/metric/bounds.h"
#include "tessera/metric/bvh.h"
#include "tessera/metric/sampling.h"

namespace tessera::metric {

namespace {

constexpr std::size_t kBlock = 4096;

unsigned thread_count(unsigned requested) {
  if (requested > 0) return requested;
  const unsigned hw = std::thread::hardware_concurrency();
  return hw == 0 ? 1 : hw;
}

struct BlockStats {
  double max = 0, min = std::numeric_limits<double>::infinity(), sum = 0, sum2 = 0;
};

DirectionReport run_direction(const Mesh& from, const TriangleBvh& to, const MeasureOptions& options, double diagonal,
                              std::vector<float>* vertex_distance_out) {
  DirectionReport rep;
  SampleOptions so;
  so.samples = options.samples;
  so.seed = options.seed;
  so.edge_share = options.edge_share;
  const SampleSet set = sample_surface(from, so);
  const std::size_t n = set.points.size();
  const std::size_t nv = set.vertex_samples;
  std::vector<double> vdist(nv);
  std::vector<std::uint32_t> vtri(nv);
  const std::size_t nblocks = (n + kBlock - 1) / kBlock;
  std::vector<BlockStats> blocks(nblocks);
  std::atomic<std::size_t> next{0};
  auto worker = [&] {
    for (;;) {
      const std::size_t blk = next.fetch_add(1, std::memory_order_relaxed);
      if (blk >= nblocks) return;
      BlockStats s;
      std::uint32_t hint = TriangleBvh::kNoHint;
      const std::size_t end = std::min(n, (blk + 1) * kBlock);
      for (std::size_t i = blk * kBlock; i < end; ++i) {
        const ClosestHit h = to.closest(set.points[i], hint);
        hint = h.triangle;
        const double d = std::sqrt(h.distance2);
        s.max = std::max(s.max, d);
        s.min = std::min(s.min, d);
        s.sum += d;
        s.sum2 += d * d;
        if (i < nv) {
          vdist[i] = d;
          vtri[i] = h.triangle;
        }
      }
      blocks[blk] = s;
    }
  };
  const unsigned threads = std::max(1u, std::min<unsigned>(thread_count(options.threads),
                                                           static_cast<unsigned>(nblocks)));
  {
    std::vector<std::thread> pool;
    for (unsigned t = 1; t < threads; ++t) pool.emplace_back(worker);
    worker();
    for (auto& th : pool) th.join();
  }
  BlockStats total;
  for (const BlockStats& s : blocks) {
    total.max = std::max(total.max, s.max);
    total.min = std::min(total.min, s.min);
    total.sum += s.sum;
    total.sum2 += s.sum2;
  }
  rep.samples = n;
  rep.max = total.max;
  rep.min = n > 0 ? total.min : 0.0;
  rep.mean = n > 0 ? total.sum / static_cast<double>(n) : 0.0;
  rep.rms = n > 0 ? std::sqrt(total.sum2 / static_cast<double>(n)) : 0.0;
  rep.lower_bound = rep.upper_bound = rep.max;
  if (options.tolerance > 0) {
    rep.bounds_computed = true;
    if (from.num_faces() == 0) {
      rep.bounds_converged = true;  // a point set: the vertex samples are the whole set
    } else {
      BoundOptions bo;
      bo.tolerance = options.tolerance * diagonal;
      bo.max_subdivisions = options.max_subdivisions;
      bo.threads = thread_count(options.threads);
      const BoundResult br = certify_one_sided(from, vdist, vtri, to, rep.max, bo);
      rep.lower_bound = br.lower;
      rep.upper_bound = br.upper;
      // The refinement probes are points of A too: report the largest distance found anywhere.
      rep.max = std::max(rep.max, br.lower);
      rep.bounds_converged = br.converged;
      rep.bound_subdivisions = br.subdivisions;
    }
  }
  if (diagonal > 0) {
    rep.max_rel = rep.max / diagonal;
    rep.mean_rel = rep.mean / diagonal;
    rep.rms_rel = rep.rms / diagonal;
  }
  if (vertex_distance_out) {
    vertex_distance_out->resize(nv);
    for (std::size_t i = 0; i < nv; ++i) (*vertex_distance_out)[i] = static_cast<float>(vdist[i]);
  }
  return rep;
}

// Samples are held in memory (24 bytes each): refuse counts that cannot fit rather than fail half-way.
constexpr std::uint64_t kMaxSamples = 400'000'000;

Status check_samples(const MeasureOptions& o, const Mesh& m) {
  const std::uint64_t n = o.samples == 0 ? default_sample_count(m) : o.samples;
  if (n > kMaxSamples)
    return make_error(ErrorCode::kLimit, fmt::format("{} samples per direction requested; the limit is {}", n,
                                                     kMaxSamples));
  return {};
}

Status check_mesh(const Mesh& m, const char* name) {
  Status s = m.validate();
  if (!s.ok()) return make_error(s.error().code, fmt::format("mesh {}: {}", name, s.error().message));
  if (m.num_vertices() == 0) return make_error(ErrorCode::kInvalidInput, fmt::format("mesh {} is empty", name));
  return {};
}

}  // namespace

TriangleBvh target_bvh(const Mesh& m) {
  return m.num_faces() > 0 ? TriangleBvh::from_mesh_faces(m) : TriangleBvh::from_points(m);
}

Result<DirectionReport> one_sided_distance(const Mesh& from, const Mesh& to, const MeasureOptions& options,
                                           double diagonal, std::vector<float>* vertex_distance) {
  TESSERA_TRY(check_mesh(from, "from"));
  TESSERA_TRY(check_mesh(to, "to"));
  TESSERA_TRY(check_samples(options, from));
  const TriangleBvh bvh = target_bvh(to);
  return run_direction(from, bvh, options, diagonal, vertex_distance);
}

namespace {

// Both directions with A's tree given (a_bvh) or built here (a_bvh == nullptr; in parallel with B's when threads
// allow, as before).
Result<HausdorffReport> measure_impl(const Mesh& a, const TriangleBvh* a_bvh, const Mesh& b,
                                     const MeasureOptions& options) {
  TESSERA_TRY(check_mesh(a, "A"));
  TESSERA_TRY(check_mesh(b, "B"));
  if (b.num_faces() == 0)
    return make_error(ErrorCode::kInvalidInput, "mesh B has no faces (only A may be a point cloud)");
  TESSERA_TRY(check_samples(options, a));
  if (options.both_directions) TESSERA_TRY(check_samples(options, b));
  HausdorffReport rep;
  rep.diagonal = a.bounding_box().diagonal();
  TriangleBvh bvh_a, bvh_b;
  if (a_bvh) {
    bvh_b = target_bvh(b);
  } else if (options.both_directions && thread_count(options.threads) > 1) {
    std::thread ta([&] { bvh_a = target_bvh(a); });
    bvh_b = target_bvh(b);
    ta.join();
  } else {
    bvh_b = target_bvh(b);
    if (options.both_directions) bvh_a = target_bvh(a);
  }
  const TriangleBvh& tree_a = a_bvh ? *a_bvh : bvh_a;
  rep.a_to_b = run_direction(a, bvh_b, options, rep.diagonal,
                             options.vertex_distances ? &rep.a_vertex_distance : nullptr);
  if (options.both_directions) rep.b_to_a = run_direction(b, tree_a, options, rep.diagonal, nullptr);
  rep.hausdorff = std::max(rep.a_to_b.max, rep.b_to_a.max);
  rep.hausdorff_lower = std::max(rep.a_to_b.lower_bound, rep.b_to_a.lower_bound);
  rep.hausdorff_upper = std::max(rep.a_to_b.upper_bound, rep.b_to_a.upper_bound);
  return rep;
}

}  // namespace

Result<HausdorffReport> measure_distance(const Mesh& a, const Mesh& b, const MeasureOptions& options) {
  return measure_impl(a, nullptr, b, options);
}

Result<HausdorffReport> measure_distance(const Mesh& a, const TriangleBvh& a_bvh, const Mesh& b,
                                         const MeasureOptions& options) {
  return measure_impl(a, &a_bvh, b, options);
}

}  // namespace tessera::metric
