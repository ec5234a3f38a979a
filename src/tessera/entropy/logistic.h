// The logistic domain of binary probabilities, shared by the mixing coders (connectivity: edgebreaker.h's
// MixedBit / RefinedBit; geometry: prediction.cpp): stretch st(p) = ln(p / (1 - p)) and its inverse squash, as in
// Mahoney's PAQ / lpaq mixers, and lpaq's adaptive probability map (secondary estimation).
//
// Contract: integer only, so that encoder and decoder agree on every platform. squash(d) maps d in 1/256 units
// (clamped to +-2047) to a 12-bit probability by interpolating a 33-entry table; kStretch[q] is its inverse from
// below for 12-bit q (squash(kStretch[q]) >= q, kStretch[squash(d)] <= d); kSquash is squash() tabulated
// (kSquash[d + 2047] == squash(d) for |d| <= 2047). Constant tables only, no state.
#pragma once

#include <array>
#include <cstdint>

namespace tessera::entropy {

inline constexpr std::int32_t kSquashKnots[33] = {1,    2,    3,    6,    10,   16,   27,   45,   73,   120,  194,
                                                  310,  488,  747,  1101, 1546, 2047, 2549, 2994, 3348, 3607, 3785,
                                                  3901, 3975, 4022, 4050, 4068, 4079, 4085, 4089, 4092, 4093, 4094};
constexpr std::int32_t squash(std::int32_t d) {
  if (d > 2047) return 4095;
  if (d < -2047) return 0;
  const std::int32_t w = d & 127, i = (d >> 7) + 16;
  return (kSquashKnots[i] * (128 - w) + kSquashKnots[i + 1] * w + 64) >> 7;
}
constexpr std::array<std::int16_t, 4096> make_stretch() {
  std::array<std::int16_t, 4096> t{};
  std::int32_t pi = 0;
  for (std::int32_t x = -2047; x <= 2047; ++x) {
    const std::int32_t v = squash(x);
    for (std::int32_t i = pi; i <= v; ++i) t[static_cast<std::size_t>(i)] = static_cast<std::int16_t>(x);
    pi = v + 1;
  }
  for (std::int32_t i = pi; i < 4096; ++i) t[static_cast<std::size_t>(i)] = 2047;
  return t;
}
inline constexpr std::array<std::int16_t, 4096> kStretch = make_stretch();
constexpr std::array<std::int16_t, 4095> make_squash() {
  std::array<std::int16_t, 4095> t{};
  for (std::int32_t d = -2047; d <= 2047; ++d) t[static_cast<std::size_t>(d + 2047)] = static_cast<std::int16_t>(squash(d));
  return t;
}
inline constexpr std::array<std::int16_t, 4095> kSquash = make_squash();

// Secondary estimation (an adaptive probability map, as in Mahoney's lpaq): a mixed probability refined by a
// 33-knot piecewise-linear map over its stretch, one table per context; 16-bit probabilities of a 0.
// The initial map is the identity: knot i holds squash((i - 16) * 128) as a 16-bit probability.
constexpr std::array<std::uint16_t, 33> make_apm_identity() {
  std::array<std::uint16_t, 33> t{};
  for (int i = 0; i < 33; ++i) t[static_cast<std::size_t>(i)] = static_cast<std::uint16_t>(squash((i - 16) * 128) * 16);
  return t;
}
inline constexpr std::array<std::uint16_t, 33> kApmIdentity = make_apm_identity();
struct ApmTable {
  std::uint16_t t[33];
  ApmTable() {
    for (int i = 0; i < 33; ++i) t[i] = kApmIdentity[static_cast<std::size_t>(i)];
  }
  // The map's 16-bit estimate at stretch s (1/256 units, -2047..2047), interpolated between the two knots around
  // it; `knot` is set to the nearer one (the one update() moves).
  std::int32_t at(std::int32_t s, std::int32_t& knot) const {
    const std::int32_t q = s + 2048;  // 1..4095
    const std::int32_t lo = q >> 7, w = q & 127;
    knot = w < 64 ? lo : lo + 1;
    return (t[lo] * (128 - w) + t[lo + 1] * w) >> 7;
  }
  // Moves `knot` 1/2^rate of the way to the coded bit.
  void update(std::int32_t knot, int bit, int rate) {
    const std::int32_t target = bit ? 0 : 65535, cur = t[knot];
    t[knot] = static_cast<std::uint16_t>(cur + ((target - cur) >> rate));
  }
};

}  // namespace tessera::entropy
