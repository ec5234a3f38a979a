// Exact integer rotation by lifting (Daubechies & Sweldens, "Factoring wavelet transforms into lifting steps",
// 1998): a plane rotation by theta is the three shears x += t*y, y -= s*x, x += t*y with t = tan(theta/2) and
// s = sin(theta); with every shear rounded to integers the inverse (the same shears in reverse order with the
// opposite signs) is exact, so an encoder and a decoder can code residuals in a rotated frame losslessly.
// Two plane rotations (x-y, then x-z), after an optional half turn in x-y, map a unit normal onto +x: the
// single-rate geometry coder (prediction.cpp) and the progressive ring-position coder
// (progressive/progressive_common.h) each compute the coefficients from their normal and share these shears.
#pragma once

#include <array>
#include <cstdint>

namespace tessera::codec {

constexpr int kLiftFrac = 14;  // fixed-point bits of the lifting coefficients (|t|, |s| <= 2^kLiftFrac)

// round(t * y / 2^kLiftFrac), the one rounding step of a shear.
inline std::int64_t lift_shear(std::int64_t t, std::int64_t y) {
  return (t * y + (std::int64_t{1} << (kLiftFrac - 1))) >> kLiftFrac;
}

struct LiftingRotation {
  bool flip = false;                            // negate x and y before the rotations
  std::int32_t t1 = 0, s1 = 0, t2 = 0, s2 = 0;  // the two plane rotations' coefficients, kLiftFrac bits
  // World -> rotated frame. Exact inverse: inverse(forward(x, y, z)) == (x, y, z) for every 64-bit input whose
  // intermediate products do not overflow (|x|, |y|, |z| < 2^40).
  std::array<std::int64_t, 3> forward(std::int64_t x, std::int64_t y, std::int64_t z) const {
    if (flip) x = -x, y = -y;
    x += lift_shear(t1, y);
    y -= lift_shear(s1, x);
    x += lift_shear(t1, y);
    x += lift_shear(t2, z);
    z -= lift_shear(s2, x);
    x += lift_shear(t2, z);
    return {x, y, z};
  }
  std::array<std::int64_t, 3> inverse(std::int64_t x, std::int64_t y, std::int64_t z) const {
    x -= lift_shear(t2, z);
    z += lift_shear(s2, x);
    x -= lift_shear(t2, z);
    x -= lift_shear(t1, y);
    y += lift_shear(s1, x);
    x -= lift_shear(t1, y);
    if (flip) x = -x, y = -y;
    return {x, y, z};
  }
};

}  // namespace tessera::codec
