// Uniform scalar quantization of positions on a cubic grid over the bounding box's largest side.
//
// Contract: with Q bits the grid has 2^Q - 1 steps over `side` (the largest bbox extent), so every coordinate
// is within step/2 of its cell centre (plus float rounding, which max_error() measures exactly). A zero side
// (all vertices equal) quantizes everything to 0 and dequantizes exactly. O(V).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "tessera/core/result.h"
#include "tessera/core/vec.h"

namespace tessera::codec {

struct Quantizer {
  Vec3f origin{0, 0, 0};
  float side = 0.0f;
  int bits = 12;

  // Computes origin/side from the points (empty input gives side 0).
  static Quantizer fit(std::span<const Vec3f> points, int bits);
  double step() const { return side > 0 ? static_cast<double>(side) / static_cast<double>((1u << bits) - 1u) : 0.0; }
  std::uint32_t max_code() const { return (1u << bits) - 1u; }
  std::uint32_t quantize(float x, int axis) const;
  float dequantize(std::uint32_t q, int axis) const {
    return static_cast<float>(static_cast<double>(origin[axis]) + static_cast<double>(q) * step());
  }
  // Largest |dequantize(quantize(p)) - p| over all coordinates.
  double max_error(std::span<const Vec3f> points) const;
};

// Smallest bits in [1, 24] whose measured max error is <= max_error (24 if none is).
int choose_bits(std::span<const Vec3f> points, double max_error);

// The encoders' rule for their options: max_error > 0 picks choose_bits(points, max_error), otherwise `bits`
// must be in 1..24 (kInvalidInput).
Result<int> resolve_bits(std::span<const Vec3f> points, int bits, double max_error);

}  // namespace tessera::codec
