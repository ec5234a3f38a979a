// Deering's generalized triangle mesh (1995): connectivity as a stream of vertex commands driving a generalized
// triangle strip and a 16-entry mesh buffer (seed 000, slides 41-42; docs/gtm.md).
//
// Every command carries a 2-bit code (restart with either winding, replace oldest, replace middle), a push bit
// (the vertex also enters the mesh buffer) and the vertex: a new one (the next vertex of the geometry stream),
// a mesh-buffer reference (4 bits: depth from the top, 0 = last pushed) or, where the vertex has fallen out of the
// buffer, one of our two escapes (Deering re-sends such a vertex instead): an adjacency reference (its position
// among the already decoded neighbours of the two register vertices the new triangle keeps) or, failing that, a
// global reference to an earlier vertex.
// Decoder state: registers (oldest a, middle b, newest c) and a winding flag. Restart starts a strip whose first
// triangle is completed by the next two commands (their codes are implied); replace oldest draws (b, c, d) and
// flips the winding; replace middle draws (a, c, d) and keeps it. A triangle is (a, b, c) or, when flipped, (b, a, c).
//
// Contract:
// - build_gtm: mesh must pass validate() and be all triangles (kUnsupported otherwise). Covers every face,
//   degenerate and duplicate ones included (as one-triangle strips); triangle order follows strips::stripify with
//   bounded, side-by-side strips. Vertices are numbered in order of first use; vertex_order maps that numbering
//   back to input ids (unreferenced vertices are not in it). O(F) time and memory.
// - run_gtm: replays commands into oriented triangles in first-use numbering; kCorrupt on an impossible command
//   (reference to an empty buffer slot or a not yet decoded vertex, a continuation with no strip).
// - write_gtm / read_gtm: adaptive binary range coding of the command stream (tessera::entropy). read_gtm never
//   trusts the stream: the triangle count must be <= max_triangles and every vertex number < max_vertices, an
//   exhausted stream is kTruncated, and it stops after exactly the declared triangles.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "tessera/core/mesh.h"
#include "tessera/core/result.h"

namespace tessera::gtm {

inline constexpr int kBufferSize = 16;

enum class Code : std::uint8_t { kRestart = 0, kRestartFlipped = 1, kReplaceOldest = 2, kReplaceMiddle = 3 };
enum class Ref : std::uint8_t { kNew = 0, kBuffer = 1, kGlobal = 2, kAdjacent = 3 };

struct Command {
  Code code = Code::kReplaceOldest;  // implied (not coded) for the two commands that follow a restart
  Ref ref = Ref::kNew;
  bool push = false;
  std::uint32_t vertex = 0;  // first-use number of the vertex (for kNew: the next unused number)
  std::uint8_t depth = 0;    // kBuffer: mesh-buffer depth from the top (0 = most recently pushed)
  std::uint32_t adj = 0;     // kAdjacent: position in the decoded-neighbour list of the strip edge's vertices
};

struct GtmOptions {
  std::uint32_t strip_triangles = 0;   // strip length bound (side-by-side strips keep the neighbour's vertices buffered)
  std::uint32_t push_window = 10;      // push a vertex only if it is used again within this many commands
  std::uint32_t refresh_depth = 9;     // re-push a buffered vertex found at this depth or deeper if used again soon
  std::uint32_t adjacent_first = 4;    // prefer an adjacency reference over a buffered one when its position is below
};

struct GtmProgram {
  std::vector<Command> commands;
  std::vector<std::uint32_t> vertex_order;  // first-use number -> input vertex id
  std::uint64_t triangles = 0;
};

struct GtmStats {
  std::uint64_t triangles = 0, strips = 0, vertices = 0;
  std::uint64_t commands = 0, replace_oldest = 0, replace_middle = 0;
  std::uint64_t buffer_refs = 0, adjacent_refs = 0, global_refs = 0, pushes = 0;
  // Deering's fixed-width fields, 2 code + 1 push + 1 new/ref (+4 depth) per command, counting each escape as a
  // re-sent vertex (4 bits here, plus its coordinates in the geometry stream, which this figure leaves out).
  std::uint64_t deering_bits = 0;
  std::uint64_t coded_bits = 0;    // write_gtm's output
};

Result<GtmProgram> build_gtm(const Mesh& mesh, const GtmOptions& options = {});
Result<std::vector<std::array<std::uint32_t, 3>>> run_gtm(std::span<const Command> commands);
GtmStats gtm_stats(const GtmProgram& program);

// Slide 42 notation: "R 6 P RO 1 RO 7 P ..." with new vertices by first-use number and buffer references as
// -depth counted from 1 at the top ("G<n>" for a global reference; "R'" for the flipped restart).
std::string format_gtm(std::span<const Command> commands);

void write_gtm(const GtmProgram& program, std::string& out);
struct GtmDecoded {
  std::vector<Command> commands;
  std::vector<std::array<std::uint32_t, 3>> triangles;
  std::uint32_t vertices = 0;  // distinct vertices used (first-use numbers 0..vertices-1)
};
Result<GtmDecoded> read_gtm(std::span<const std::uint8_t> bytes, std::uint64_t max_triangles,
                            std::uint64_t max_vertices);

}  // namespace tessera::gtm
