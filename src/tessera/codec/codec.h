// Single-rate mesh codec API (.tess container). Implemented by codec/*.cpp; see docs/format.md.
//
// Contract:
// - encode_mesh: input must pass Mesh::validate() and have only triangles (kUnsupported otherwise for now).
//   Connectivity is lossless up to a renumbering of vertices (each triangle's orientation kept, including
//   degenerate/duplicate faces, non-manifold edges/vertices and isolated vertices); positions are quantized to
//   `bits` per coordinate on a uniform grid over the bounding box's largest side.
// - decode_mesh never trusts a count, size or offset from the stream; every failure is kCorrupt/kTruncated/kLimit
//   with a message naming the section and byte offset.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "tessera/core/mesh.h"
#include "tessera/core/result.h"

namespace tessera {

// Connectivity coder; the value is the .tess header's codec id. Geometry coding is the same for all.
enum class CodecId : std::uint8_t {
  kEdgebreaker = 1,  // Edgebreaker CLERS (default)
  kStrips = 2,       // generalized triangle strips (codec/strips/strip_coder.h)
  kGtm = 3,          // Deering's generalized triangle mesh (codec/gtm/gtm.h)
  kShelling = 4,     // De Floriani, Magillo & Puppo shelling order (codec/shelling/shelling.h)
  kSurgery = 5,      // Taubin & Rossignac topological surgery (codec/surgery/surgery.h)
  kGuided = 6,       // geometry-guided connectivity, seed 001 (codec/guided/guided.h)
  kProgressive = 7,  // progressive stream: base mesh + refinement batches (codec/progressive/progressive.h)
  kFast = 8,         // Edgebreaker + multi-parallelogram on adaptive rANS, for decoding speed (codec/fast/fast.h)
};

// The codecs `tessera encode --codec` and `tessera compare` offer, with their CLI names, in display order.
struct CodecInfo {
  CodecId id;
  const char* name;
  const char* summary;
};
std::span<const CodecInfo> available_codecs();
const CodecInfo* find_codec(std::string_view name);  // nullptr if unknown
const char* codec_name(CodecId id);                  // "unknown" if not in available_codecs()

struct EncodeOptions {
  CodecId codec = CodecId::kEdgebreaker;
  int bits = 12;             // 1..24 quantization bits per coordinate
  double max_error = -1.0;   // if > 0: choose the smallest bits whose per-coordinate error <= max_error
  // kGuided only: code every position first (Morton order), then the connectivity ranked with all positions
  // known; default codes each new vertex's position right at its connectivity code (codec/guided/guided.h).
  bool guided_positions_first = false;
  // Threads the encoder may use (0 = std::thread::hardware_concurrency(), 1 = this thread only). The stream is
  // byte-identical for every value; today only the default codec's geometry trials use a second thread.
  unsigned threads = 0;
};

struct EncodeStats {
  std::uint64_t vertices = 0, faces = 0;
  int bits = 0;
  std::uint64_t bytes = 0;
  std::uint64_t header_bytes = 0;
  std::uint64_t connectivity_bits = 0;
  std::uint64_t geometry_bits = 0;
  double max_error = 0.0;    // max per-coordinate quantization error actually produced (absolute units)
  // Decoded vertex i is input vertex decoded_to_input[i] (filled only when stats are requested); decoded faces
  // are the input's non-degenerate faces in traversal order followed by the degenerate ones.
  std::vector<std::uint32_t> decoded_to_input;
  // Codec-specific figures (e.g. the guided codec's E_G), reported by `tessera encode --json` as extra keys.
  std::vector<std::pair<std::string, double>> extra;
};

struct DecodeOptions {
  bool verify_checksum = true;  // false only for fuzzing/tests that must reach the section decoders
  // Threads the decoder may use (0 = std::thread::hardware_concurrency(), 1 = this thread only). The output is the
  // same for every value; today only the fast codec pipelines its geometry pass on a second thread.
  unsigned threads = 0;
};

Result<std::string> encode_mesh(const Mesh& mesh, const EncodeOptions& options = {}, EncodeStats* stats = nullptr);
Result<Mesh> decode_mesh(std::span<const std::uint8_t> bytes, const DecodeOptions& options = {});

namespace codec::fast {
class Decoder;
}
// A reusable decoder for repeated decodes (streamed assets, benchmarks): decode() gives exactly what decode_mesh
// gives for the same bytes and options, but keeps what a fresh call would set up again; today the fast codec's
// geometry thread (codec/fast/fast.h, fast::Decoder), created by the first fast-codec decode that pipelines and
// parked between decodes, so that later ones pipeline from 1,024 vertices on without a thread's creation. One
// decode at a time per object; owned by the caller.
class MeshDecoder {
 public:
  MeshDecoder();
  ~MeshDecoder();
  MeshDecoder(const MeshDecoder&) = delete;
  MeshDecoder& operator=(const MeshDecoder&) = delete;
  Result<Mesh> decode(std::span<const std::uint8_t> bytes, const DecodeOptions& options = {});

 private:
  std::unique_ptr<codec::fast::Decoder> fast_;
};

}  // namespace tessera
