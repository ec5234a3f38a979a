// Mesh simplification by quadric error metrics (Garland & Heckbert 1997): repeated full-edge collapses in
// cheapest-first order (exact with `greedy`, by passes otherwise), each placing the merged vertex where the sum of
// its two quadrics is smallest.
//
// Contract:
// - Input: mesh.validate() must succeed (else kInvalidInput) and the mesh must have at least one face
//   (kInvalidInput). Faces of degree > 3 are fan-triangulated first (SimplifyStats::triangulated_faces counts them;
//   the output is then a triangle mesh). Faces with a repeated vertex index are kept unchanged.
// - Stopping: collapses stop as soon as the face count is <= target_faces (so the result has target_faces or
//   target_faces - 1 faces when enough collapses are legal), or, when max_error > 0, before the first collapse whose
//   error would exceed max_error (absolute distance, model units). Both may be set; the first reached wins.
//   With max_error > 0 quadrics are unweighted, so the reported error sqrt(Q(p)) bounds the distance of every new
//   vertex to every original face plane it accumulated (a conservative proxy for the Hausdorff distance, not a
//   certificate); otherwise they are weighted by face area plus a floor of 0.3 x the mean face area.
// - Preserved: topology (the link condition: genus, components and boundary loops of every manifold part never
//   change), boundaries (penalty planes through each boundary edge keep boundary vertices on the boundary; an
//   interior edge joining two boundary vertices never collapses), orientation (no face normal turns by 90 degrees
//   or more in a collapse, no face collapses to zero area). Vertices on a non-manifold edge, non-manifold vertices
//   (more than one fan) and vertices of degenerate faces never move and are never merged.
// - Output: only vertices referenced by a surviving face, in their input order; faces in input order; per-vertex
//   quality/colour of the surviving vertex are kept. The input is not modified.
// - Deterministic: the same input and options always give the same output.
// - Orientation: on a manifold edge whose two faces run the same way (inconsistent orientation) the batched scheme
//   may never try the edge; nothing else changes.
// Complexity: O(F log F) time either way (batched: a few radix-sorted passes over the edges; greedy: a heap of
// edges with lazy invalidation by per-vertex versions), O(V + F) memory in flat arrays; one thread.
#pragma once

#include <cstdint>

#include "tessera/core/mesh.h"
#include "tessera/core/result.h"

namespace tessera {

struct SimplifyOptions {
  std::uint64_t target_faces = 0;  // stop at <= this many faces (0 = only max_error stops)
  double max_error = 0.0;          // > 0: never perform a collapse with error above this (model units)
  double boundary_weight = 3.0;  // weight of the boundary penalty planes relative to face planes
  double max_normal_turn_cos = 0.0;  // reject a collapse turning a face normal to cos(angle) <= this
  // false (default): passes of independent collapses in cost order (fast); true: one global heap, strictly
  // cheapest collapse first (slower, sometimes slightly lower error). Same guarantees either way.
  bool greedy = false;
};

struct SimplifyStats {
  std::uint64_t input_vertices = 0, input_faces = 0;
  std::uint64_t output_vertices = 0, output_faces = 0;
  std::uint64_t triangulated_faces = 0;  // input n-gons (n > 3) fan-triangulated first
  std::uint64_t collapses = 0;
  std::uint64_t rejected_link = 0, rejected_flip = 0, rejected_locked = 0;
  std::uint64_t locked_vertices = 0;     // non-manifold / degenerate vertices frozen
  double max_collapse_error = 0.0;       // largest sqrt(quadric error) of a performed collapse (see contract)
  double seconds = 0.0;
};

Result<Mesh> simplify(const Mesh& mesh, const SimplifyOptions& options, SimplifyStats* stats = nullptr);

}  // namespace tessera
