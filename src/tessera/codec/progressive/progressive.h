// Progressive compression (CodecId::kProgressive, docs/progressive.md): a base mesh coded by the single-rate
// Edgebreaker machinery, then batches of independent vertex splits from coarse to fine. Every prefix of the
// stream that ends on a batch boundary decodes to a valid coarser mesh (a "level of detail", LOD); the whole
// stream decodes to the input exactly (connectivity up to a renumbering, positions within half a quantization
// step), like encode_mesh.
//
// Contract:
// - progressive_encode: input must pass Mesh::validate() and be all triangles (kInvalidInput / kUnsupported).
//   Anything is accepted (boundaries, non-manifold edges and vertices, duplicate and degenerate faces, isolated
//   vertices): only half-edge collapses u -> v between two "clean" vertices (a single closed fan of >= 3 distinct
//   faces, no repeated index, every edge shared by exactly two consistently oriented faces) that satisfy the link
//   condition are performed, so every split is exactly invertible; everything else stays in the base mesh.
//   Positions of the coarse levels are exact input positions (a half-edge collapse moves nothing).
//   options.method == kRemoval (removal.h): vertex removals instead, only of clean vertices of degree <= 8 whose
//   hole has a retriangulation with new edges only (same guarantees: topology kept, positions exact).
//   The LOD table (stream length, per LOD its precision and Hausdorff distance to the full decoded mesh measured
//   with metric::measure_distance at encode time) is stored at the front of the stream; each LOD's record opens
//   with its size, its checksum (CRC-16 up to 256 bytes, else CRC-32) and its vertex counts.
//   Cost: O(F log F) for the simplification plus one sampled Hausdorff measure per LOD.
// - progressive_lods: reads the header, the LOD table and the size and counts at the start of every LOD record
//   the bytes hold (validated: within the stream, counts consistent); no decoding. O(number of LODs).
// - progressive_decode: decodes LOD `lod` (0 = base mesh, lods-1 = full mesh; -1 = the finest LOD the bytes
//   hold). A stream cut inside LOD k+1 decodes to LOD k (info->truncated = true); a stream cut before the end of
//   the base mesh is kTruncated; a byte flip is kCorrupt (header CRC-16 and per-LOD CRC-16/32 unless verify_checksum is false, then
//   the decoder's own checks: never a crash, never an invalid mesh). Allocation is bounded by the LOD table,
//   whose counts are checked against the bytes each LOD occupies. O(V + F) for the decoded LOD.
// - ProgressiveDecoder: streaming form of the same decoder. feed() appends bytes as they arrive and decodes every
//   LOD that became complete; mesh() is the finest complete LOD (empty before the base mesh is complete). After
//   an error every further feed() returns the same error. Feeding the bytes in any chunking gives the same meshes.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "tessera/codec/codec.h"
#include "tessera/core/mesh.h"
#include "tessera/core/result.h"

namespace tessera {

// How the encoder simplifies (header byte 17): half-edge collapses coded as vertex splits, or removals of
// vertices of degree <= 8 coded as triangle + edge-swap sequence (docs/progressive.md, codec/progressive/removal.h).
enum class ProgressiveMethod : std::uint8_t { kCollapse = 0, kRemoval = 1 };

struct ProgressiveOptions {
  ProgressiveMethod method = ProgressiveMethod::kCollapse;
  int bits = 12;                 // 1..24 quantization bits per coordinate
  double max_error = -1.0;       // if > 0: choose bits as encode_mesh does
  std::uint32_t max_batches = 40;         // at most this many refinement batches (LODs = batches + 1)
  double min_batch_fraction = 0.01;       // stop simplifying when a batch would remove fewer vertices than this
  double cost_quantile = 0.5;             // a batch only performs collapses priced below this quantile
  // kCollapse: of those, a collapse whose distance bound (full mesh <-> its new fan, both ways, carried per face
  // through the collapses) exceeds this quantile of theirs and the mesh's bound so far waits for a later pass.
  // 0 or 1: no veto.
  double bound_quantile = 0.75;
  double removal_cost_quantile = 0.75;    // kRemoval: a batch only removes vertices priced below this quantile
  std::uint64_t hausdorff_samples = 8000;  // per direction and LOD; 0 skips the measure (stores 0)
  // kCollapse: coarse LODs at reduced precision. LOD k's precision is the smallest number of bits whose grid's
  // half step is at most this fraction of the LOD's Hausdorff distance (measured in a first pass at full
  // precision; with hausdorff_samples = 0 estimated from its mean edge length), never below LOD k-1's; the last
  // LOD has `bits`. 0: every LOD at `bits`.
  double coarse_step_fraction = 0.25;
  // The same rule with this fraction (when > 0) at the LODs of at most small_lod_share x the full mesh's vertices.
  // 0.4 since the distance veto (docs/progressive.md "Distance veto"): fandisk's 5 % cell; 0 = off.
  double coarse_small_fraction = 0.4;
  double small_lod_share = 0.05;
  // kCollapse, with coarse levels and a measure (two passes): the base mesh is the finest LOD of the first pass
  // whose single-rate (Edgebreaker) coding at its own precision lets header + base record fit in this share of
  // the estimated stream; the simplification stops there, the coarser LODs are not coded. 0: the base is what
  // the simplification leaves (every pass coded as a batch).
  double base_share = 0.01;
  // That choice also tries the base at 1..base_precision_drops bits below the precision rule's (a finer base in
  // the same bytes) and keeps the one closest to the full mesh.
  int base_precision_drops = 2;
  // kCollapse, two passes: a LOD ends just below each of these shares of the stream (the batch spanning it is cut
  // in two, its costliest collapses first; one more coding pass without measure finds the offsets). 0 = unused.
  std::array<double, 3> budget_shares = {0.01, 0.05, 0};
  // Snap of the new vertices' positions to their ring's coordinates (header flags bit 0; docs/progressive.md
  // "Snap"): -1 = the encoder's choice (codes the positions both ways in the first of its two passes and keeps
  // the smaller by 1 %; off when there is a single pass), 0 = off, 1 = on.
  int snap = -1;
};

struct LodInfo {
  // Known only for the LODs whose record starts within the bytes read (ProgressiveHeader::known_lods: each LOD's
  // size and counts open its record); for the others begin_offset = end_offset = stream_bytes, counts 0.
  std::uint64_t begin_offset = 0;    // first byte of this LOD's record
  std::uint64_t end_offset = 0;      // bytes needed to decode this LOD (prefix length)
  std::uint64_t payload_offset = 0;  // first byte of its coded payload (after size, checksum and counts)
  std::uint32_t vertices = 0, faces = 0;
  // Precision of the positions at this LOD (<= ProgressiveHeader::bits; the last LOD's is bits): the vertices
  // this LOD adds are coded on that grid, and those decoded before are refined to it.
  int bits = 0;
  // Symmetric sampled Hausdorff distance to the full mesh, model units, as stored: rounded up to the table's
  // log code (steps of 2^(1/32), at most 2.2 % above), never below the measured value.
  float hausdorff = 0;
};

struct ProgressiveHeader {
  std::uint32_t num_vertices = 0, num_faces = 0;  // of the full mesh
  int bits = 0;
  ProgressiveMethod method = ProgressiveMethod::kCollapse;
  bool snap = false;  // header flags bit 0: ring positions with the snap (PositionModels::snap_on)
  Vec3f origin{0, 0, 0};
  float side = 0;
  double diagonal = 0;   // bounding-box diagonal of the full decoded mesh (for relative errors); 0 if unknown
  std::vector<LodInfo> lods;  // lods[0] = base mesh
  std::size_t header_bytes = 0;  // fixed header + LOD table
  std::uint64_t stream_bytes = 0;  // length of the whole stream (from the header)
  std::size_t known_lods = 0;      // LODs whose offsets and counts the bytes read give (all for a whole stream)
};

struct ProgressiveStats {
  std::uint64_t base_bytes = 0;         // LOD 0 payload
  std::uint64_t connectivity_bits = 0;  // over the whole stream (base connectivity + split records)
  std::uint64_t geometry_bits = 0;
  std::uint64_t base_vertices = 0, base_faces = 0;
  std::uint32_t batches = 0;
  // Connectivity of the batches split into the split bits and the cut records, measured by coding each into a
  // side stream of its own (so the two add up to about, not exactly, the batches' connectivity bytes).
  std::uint64_t split_bits = 0, cut_bits = 0;
  double simplify_seconds = 0, code_seconds = 0, measure_seconds = 0;
  // kCollapse: per LOD, the simplifier's bound (model units) on the Hausdorff distance between the LOD's
  // connectivity on the full-precision positions and the full quantized mesh (the last LOD's is 0); the LOD's
  // coarser grid (LodInfo::bits) adds to it. Empty for kRemoval.
  std::vector<double> lod_bounds;
};

Result<std::string> progressive_encode(const Mesh& mesh, const ProgressiveOptions& options = {},
                                       EncodeStats* stats = nullptr, ProgressiveStats* pstats = nullptr);

Result<ProgressiveHeader> progressive_lods(std::span<const std::uint8_t> bytes, bool verify_checksum = true);

struct ProgressiveDecodeInfo {
  int lod = -1;            // LOD decoded
  int lods = 0;            // LODs in the stream
  bool truncated = false;  // the bytes end inside a later LOD (or hold fewer bytes than the stream)
};

Result<Mesh> progressive_decode(std::span<const std::uint8_t> bytes, int lod = -1,
                                ProgressiveDecodeInfo* info = nullptr, bool verify_checksum = true);

class ProgressiveDecoder {
 public:
  explicit ProgressiveDecoder(bool verify_checksum = true);
  ~ProgressiveDecoder();
  ProgressiveDecoder(const ProgressiveDecoder&) = delete;
  ProgressiveDecoder& operator=(const ProgressiveDecoder&) = delete;

  // Appends bytes and decodes every LOD now complete. Errors are sticky.
  Status feed(std::span<const std::uint8_t> bytes);
  bool has_header() const;                  // the LOD table is known
  const ProgressiveHeader& header() const;  // valid when has_header()
  int complete_lods() const;                // LODs decoded so far (0 before the base mesh)
  bool done() const;                        // every LOD decoded
  Mesh mesh() const;                        // finest complete LOD (empty mesh before any)
  std::size_t bytes_received() const;

  struct State;

 private:
  std::unique_ptr<State> s_;
};

}  // namespace tessera
