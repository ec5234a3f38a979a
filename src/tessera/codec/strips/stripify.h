// Stripification: cover a triangle mesh with generalized triangle strips (strips with swaps) for the GPU and for
// the strip-based connectivity coders (strips, gtm).
//
// A strip is a GPU index sequence s0 s1 s2 ...: triangle j is (s_j, s_j+1, s_j+2), with its first two vertices
// exchanged when j is odd (the OpenGL / Direct3D convention), and triangles with a repeated index are skipped
// (that is how a swap, "x y x d", and a degenerate join are expressed). Every non-degenerate input triangle
// appears in exactly one strip with its orientation; a triangle with a repeated vertex index draws nothing and is
// dropped (counted in dropped_degenerate).
//
// Contract:
// - stripify: mesh must pass validate() and contain only triangles (kUnsupported otherwise). Strips only cross
//   manifold, consistently oriented edges; boundary, non-manifold and inconsistently oriented edges act as
//   boundaries, so any input (many components, holes, fins, soups) is covered. O(F) time and memory (each
//   candidate strip is grown at most 6 ways from its start triangle, each step O(1)).
// - to_restart_form / to_degenerate_form: the two GPU index-buffer forms. Restart: strips separated by
//   kRestartIndex. Degenerate: one strip, consecutive strips joined by repeating the last index of one and the first
//   of the next (plus one more repeat when needed to keep the next strip's winding parity).
// - expand_strip_indices: triangles drawn by an index buffer in either form (degenerate triangles skipped).
// - validate_strips: OK iff the oriented triangles drawn by `indices` equal, as a multiset, the non-degenerate
//   triangles of `mesh` (each up to rotation, orientation kept). O(F log F).
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "tessera/core/ids.h"
#include "tessera/core/mesh.h"
#include "tessera/core/result.h"

namespace tessera::strips {

inline constexpr std::uint32_t kRestartIndex = 0xFFFFFFFFu;

struct StripifyOptions {
  // At a triangle whose natural (alternating) exit is blocked, continue through the other edge at the cost of one
  // repeated index (a swap) instead of ending the strip.
  bool allow_swaps = true;
  // Upper bound on triangles per strip (0 = unbounded). The gtm coder bounds strips to its mesh-buffer size.
  std::uint32_t max_strip_triangles = 0;
  // Start each strip next to the first triangle of the previous one (strips then run side by side, which keeps the
  // previous strip's vertices recent for buffer-based coders); otherwise start at a globally least-connected
  // triangle.
  bool follow_previous = false;
  // Grow each strip in both directions from its start triangle.
  bool grow_backward = true;
};

struct Strips {
  // All strips' GPU indices concatenated; strip s is indices[strip_begin[s] .. strip_begin[s+1]).
  std::vector<std::uint32_t> indices;
  std::vector<std::uint32_t> strip_begin{0};
  // The input faces in strip order; strip s covers face_order[face_begin[s] .. face_begin[s+1]), consecutive
  // faces of a strip sharing an edge.
  std::vector<FaceId> face_order;
  std::vector<std::uint32_t> face_begin{0};
  std::uint64_t triangles = 0;           // non-degenerate triangles covered (= face_order.size())
  std::uint64_t swaps = 0;               // repeated indices inserted for swaps
  std::uint64_t dropped_degenerate = 0;  // input triangles with a repeated vertex index

  std::size_t num_strips() const { return strip_begin.size() - 1; }
  std::span<const std::uint32_t> strip(std::size_t s) const {
    return {indices.data() + strip_begin[s], strip_begin[s + 1] - strip_begin[s]};
  }
};

Result<Strips> stripify(const Mesh& mesh, const StripifyOptions& options = {});

std::vector<std::uint32_t> to_restart_form(const Strips& strips);
std::vector<std::uint32_t> to_degenerate_form(const Strips& strips);

// Oriented triangles drawn by a strip index buffer. With restart = true, kRestartIndex separates strips.
std::vector<std::array<std::uint32_t, 3>> expand_strip_indices(std::span<const std::uint32_t> indices, bool restart);

Status validate_strips(const Mesh& mesh, std::span<const std::uint32_t> indices, bool restart);

// Summary figures (the `tessera strip --json` keys).
struct StripStats {
  std::uint64_t strips = 0, triangles = 0, swaps = 0, dropped_degenerate = 0;
  std::uint64_t restart_indices = 0;     // length of the restart form (markers included)
  std::uint64_t degenerate_indices = 0;  // length of the degenerate form
  double mean_length = 0;                // triangles per strip
  double indices_per_triangle = 0;       // restart form
  double indices_per_triangle_degenerate = 0;
};
StripStats strip_stats(const Strips& strips);

}  // namespace tessera::strips
