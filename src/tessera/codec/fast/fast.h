// The fast codec (codec id 8, `tessera encode --codec fast`): Edgebreaker connectivity and multi-parallelogram
// geometry on adaptive rANS, for decoding speed first and size second.
//
// Same traversal family as the default codec (codec/edgebreaker: closed manifold pieces, explicit S/M offsets,
// hole and glue flags, a single forward decoding pass), but every decision is one table-driven rANS symbol
// (entropy/rans.h) instead of a chain of mixed binary decisions: CLERS(+M) symbols in the context of the previous
// symbol, no valences; positions in vertex creation order, each predicted by the mean of the parallelograms
// around it whose three vertices are already decoded (Draco's multi-parallelogram, Cohen-Or et al. 2002), the
// residual of each coordinate as one symbol (exact below 16, else bit length and next bit) plus raw low bits.
// Layout of the sections: docs/format.md §9.
//
// Contract:
// - encode: as encode_mesh (codec.h): any triangle mesh (validated, triangles only), connectivity lossless up to a
//   renumbering of vertices with every face's orientation kept, positions on `quant`'s grid. O(V + F) plus the
//   S/M offset walks (each at most the loop's length; linear in practice).
// - decode: never trusts a count, size or offset from the stream (each is checked against what the section sizes
//   can justify and against the loops it walks); errors are kCorrupt / kTruncated naming the section. Memory:
//   the output mesh plus 28 B per vertex (parallelogram slots, counters, loop nodes).
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "tessera/codec/quantization.h"
#include "tessera/core/mesh.h"
#include "tessera/core/result.h"

namespace tessera::codec::fast {

struct Encoded {
  std::string connectivity, geometry;
  std::vector<std::uint32_t> final_to_input;  // decoded vertex i is input vertex final_to_input[i]
};
Result<Encoded> encode(const Mesh& mesh, const Quantizer& quant);

struct Limits {
  std::uint64_t num_vertices = 0;  // the container header's counts
  std::uint64_t num_faces = 0;
};
// threads: 0 = std::thread::hardware_concurrency(), 1 = this thread only; with two or more (and at least
// kPipelineMinVertices vertices) the geometry pass runs on a second thread behind the connectivity pass, or on
// this one after it if that thread has not started by then (whichever claims it first). The output is the same
// for every value. (Below ~16k vertices the second thread does not pay: on the 2-core VM it measured, a new
// thread ran ~0.3 ms after its creation, fandisk's whole one-thread decode takes 0.5 ms.)
constexpr std::uint64_t kPipelineMinVertices = 16384;
Result<Mesh> decode(std::span<const std::uint8_t> connectivity, std::span<const std::uint8_t> geometry,
                    const Quantizer& quant, const Limits& limits, unsigned threads = 0);

// A reusable decoder context for repeated decodes (streamed assets, benchmarks): the same results as decode() for
// every input and thread count, but the geometry pass's second thread is started once, by the first decode that
// pipelines, and parked on a condition variable between decodes, so later decodes do not pay a thread's creation
// and can pipeline from `pipeline_min_vertices` on. Owned by the caller (no global state); one decode at a time
// per object; the destructor stops and joins the thread. While it exists the thread holds its stack (the
// geometry models, 127 KB, are on it during a decode).
constexpr std::uint64_t kDecoderPipelineMinVertices = 1024;
class Decoder {
 public:
  explicit Decoder(std::uint64_t pipeline_min_vertices = kDecoderPipelineMinVertices);
  ~Decoder();
  Decoder(const Decoder&) = delete;
  Decoder& operator=(const Decoder&) = delete;
  Result<Mesh> decode(std::span<const std::uint8_t> connectivity, std::span<const std::uint8_t> geometry,
                      const Quantizer& quant, const Limits& limits, unsigned threads = 0);
  struct Worker;  // fast_decoder.cpp

 private:
  std::unique_ptr<Worker> worker_;
  std::uint64_t min_vertices_;
};

}  // namespace tessera::codec::fast
