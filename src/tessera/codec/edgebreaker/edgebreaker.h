// Edgebreaker connectivity + parallelogram-predicted geometry: the shared models of encoder and decoder.
//
// The encoder (encoder.cpp) and the decoder (decoder.cpp) run the same state machine over the boundary loops
// of the conquered region; everything that must match bit for bit between them (symbol contexts, predictors,
// residual contexts) lives here.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "tessera/codec/prediction.h"
#include "tessera/codec/quantization.h"
#include "tessera/core/mesh.h"
#include "tessera/core/result.h"
#include "tessera/entropy/range_coder.h"

namespace tessera::codec::eb {

enum Symbol : std::uint32_t { kC = 0, kL = 1, kR = 2, kE = 3, kS = 4, kM = 5 };
constexpr std::uint32_t kNumSymbols = 6;
constexpr std::uint32_t kDummy = 0xFFFFFFFEu;  // final-id placeholder for a hole's dummy vertex

// CLERS(+M) symbols. Context = the previous symbol and how many conquered triangles the two gate vertex
// occurrences already have (capped at 11): R closes the fan of the gate's end vertex, L that of its start, so
// these counts carry the valence information a valence coder would exploit. Binarised as C? / R? / L? / E? / S-M.
constexpr std::uint32_t kCountCap = 11;
constexpr std::uint32_t kCountCtx = (kCountCap + 1) * (kCountCap + 1);
struct SymbolCoder {
  entropy::WarmBitModel bit[kNumSymbols * kCountCtx][5];
  std::uint32_t prev = kC;
  static std::uint32_t cap(std::uint32_t c) { return c < kCountCap ? c : kCountCap; }
  void encode(entropy::RangeEncoder& enc, std::uint32_t s, std::uint32_t ca, std::uint32_t cb) {
    auto* m = bit[prev * kCountCtx + cap(ca) * (kCountCap + 1) + cap(cb)];
    enc.encode(m[0], s != kC);
    if (s != kC) {
      enc.encode(m[1], s != kR);
      if (s != kR) {
        enc.encode(m[2], s != kL);
        if (s != kL) {
          enc.encode(m[3], s != kE);
          if (s != kE) enc.encode(m[4], s == kM);
        }
      }
    }
    prev = s;
  }
  std::uint32_t decode(entropy::RangeDecoder& dec, std::uint32_t ca, std::uint32_t cb) {
    auto* m = bit[prev * kCountCtx + cap(ca) * (kCountCap + 1) + cap(cb)];
    std::uint32_t s = kC;
    if (dec.decode(m[0])) {
      if (!dec.decode(m[1])) {
        s = kR;
      } else if (!dec.decode(m[2])) {
        s = kL;
      } else if (!dec.decode(m[3])) {
        s = kE;
      } else {
        s = dec.decode(m[4]) ? kM : kS;
      }
    }
    prev = s;
    return s;
  }
};

// Extra payload of S and M symbols (loop offsets, stack index).
struct OffsetCoder {
  entropy::WarmBitModel dir;
  entropy::UIntModel<32, 2, entropy::WarmBitModel> offset;
  entropy::UIntModel<32, 1, entropy::WarmBitModel> stack_index;
};

// --- entry points ---

struct EncodedStreams {
  std::string meta, connectivity, geometry;
  std::vector<std::uint32_t> final_to_input;  // decoded vertex id -> input vertex id
};

// Encodes a triangle mesh (all faces triangles, validated) with positions quantized by `quant`.
Result<EncodedStreams> encode(const Mesh& mesh, const Quantizer& quant);

struct DecodeLimits {
  std::uint64_t num_vertices = 0;  // exact final counts announced by the container header
  std::uint64_t num_faces = 0;
};

// The decoded topology: `mesh` holds the faces only (non-degenerate faces in traversal order, then the
// degenerate ones; final vertex ids), `opposite` the opposite corner of every corner of the first
// `manifold_faces` faces (kNone across a cut or a hole), for the geometry predictor.
struct Connectivity {
  Mesh mesh;
  std::vector<std::uint32_t> opposite;
  std::uint64_t num_vertices = 0;  // including isolated vertices
  std::uint64_t manifold_faces = 0;
};

Result<Connectivity> decode_connectivity(std::span<const std::uint8_t> meta, std::span<const std::uint8_t> connectivity,
                                         const DecodeLimits& limits);

Result<Mesh> decode(std::span<const std::uint8_t> meta, std::span<const std::uint8_t> connectivity,
                    std::span<const std::uint8_t> geometry, const Quantizer& quant, const DecodeLimits& limits);

}  // namespace tessera::codec::eb
