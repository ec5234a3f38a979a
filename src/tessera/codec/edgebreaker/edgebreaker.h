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

#include "tessera/codec/quantization.h"
#include "tessera/core/mesh.h"
#include "tessera/core/result.h"
#include "tessera/entropy/range_coder.h"

namespace tessera::codec::eb {

enum Symbol : std::uint32_t { kC = 0, kL = 1, kR = 2, kE = 3, kS = 4, kM = 5 };
constexpr std::uint32_t kNumSymbols = 6;
constexpr std::uint32_t kDummy = 0xFFFFFFFEu;  // final-id placeholder for a hole's dummy vertex

// CLERS(+M) symbols, context = the two previous symbols. Binarised as C? / R? / L? / E? / S-vs-M.
struct SymbolCoder {
  entropy::BitModel bit[kNumSymbols * kNumSymbols][5];
  std::uint32_t ctx = kC * kNumSymbols + kC;
  void encode(entropy::RangeEncoder& enc, std::uint32_t s) {
    auto* m = bit[ctx];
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
    ctx = (ctx % kNumSymbols) * kNumSymbols + s;
  }
  std::uint32_t decode(entropy::RangeDecoder& dec) {
    auto* m = bit[ctx];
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
    ctx = (ctx % kNumSymbols) * kNumSymbols + s;
    return s;
  }
};

// Extra payload of S and M symbols (loop offsets, stack index).
struct OffsetCoder {
  entropy::BitModel dir;
  entropy::UIntModel<32, 2> offset;
  entropy::UIntModel<32, 1> stack_index;
};

using IVec3 = std::array<std::int32_t, 3>;

constexpr int kActivityContexts = 16;

// Residual coder of quantized positions: one signed model per (axis, neighbour activity).
struct GeometryCoder {
  entropy::SIntModel<25, 2> residual[3][kActivityContexts];
  entropy::SIntModel<25, 2> isolated[3];
};

// Activity of a vertex: bit length of its largest residual component (capped), used as context by neighbours.
inline std::uint8_t activity_of(const IVec3& r) {
  std::uint32_t m = 0;
  for (int k = 0; k < 3; ++k) m = std::max(m, static_cast<std::uint32_t>(r[k] < 0 ? -static_cast<std::int64_t>(r[k]) : r[k]));
  return static_cast<std::uint8_t>(std::min(entropy::bit_length(m), kActivityContexts - 1));
}

// Prediction context shared by encoder and decoder: the final ids of the gate (a, b) and of the vertex
// opposite the gate (o); any may be kDummy. `last` is the most recently coded real vertex (or kDummy).
struct PredictionInput {
  std::uint32_t a, b, o, last;
};

inline IVec3 clamp_code(const std::array<std::int64_t, 3>& p, std::int32_t max_code) {
  IVec3 r;
  for (int k = 0; k < 3; ++k) r[k] = static_cast<std::int32_t>(std::clamp<std::int64_t>(p[k], 0, max_code));
  return r;
}

// Parallelogram prediction (Touma & Gotsman 1998) a + b - o when the gate triangle is real, the gate midpoint
// when o is a dummy, a single gate vertex or the last coded vertex otherwise. Returns the context too.
inline IVec3 predict(const PredictionInput& in, std::span<const IVec3> q, std::span<const std::uint8_t> act,
                     std::int32_t max_code, int& ctx) {
  const bool ra = in.a != kDummy, rb = in.b != kDummy, ro = in.o != kDummy;
  std::array<std::int64_t, 3> p{};
  if (ra && rb) {
    ctx = (act[in.a] + act[in.b] + 1) >> 1;
    if (ro) {
      for (int k = 0; k < 3; ++k) p[k] = static_cast<std::int64_t>(q[in.a][k]) + q[in.b][k] - q[in.o][k];
    } else {
      for (int k = 0; k < 3; ++k) p[k] = (static_cast<std::int64_t>(q[in.a][k]) + q[in.b][k]) >> 1;
    }
    return clamp_code(p, max_code);
  }
  const std::uint32_t one = ra ? in.a : (rb ? in.b : in.last);
  if (one == kDummy) {
    ctx = kActivityContexts - 1;
    const std::int32_t mid = max_code / 2;
    return {mid, mid, mid};
  }
  ctx = act[one];
  return q[one];
}

// --- entry points ---

struct EncodedStreams {
  std::string meta, connectivity, geometry;
  std::vector<std::uint32_t> final_to_input;  // decoded vertex id -> input vertex id
};

// Encodes a triangle mesh (all faces triangles, validated) with positions quantized by `quant`.
EncodedStreams encode(const Mesh& mesh, const Quantizer& quant);

struct DecodeLimits {
  std::uint64_t num_vertices = 0;  // exact final counts announced by the container header
  std::uint64_t num_faces = 0;
};

Result<Mesh> decode(std::span<const std::uint8_t> meta, std::span<const std::uint8_t> connectivity,
                    std::span<const std::uint8_t> geometry, const Quantizer& quant, const DecodeLimits& limits);

}  // namespace tessera::codec::eb
