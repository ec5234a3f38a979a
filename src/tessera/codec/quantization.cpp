// Uniform quantization over the bounding box's largest side (the scheme of Deering 1995 / Touma & Gotsman 1998,
// as in Draco's position quantization). choose_bits measures the real error per candidate Q, so float rounding
// in the dequantization can never make the reported bound false.
#include "tessera/codec/quantization.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

namespace tessera::codec {

Quantizer Quantizer::fit(std::span<const Vec3f> points, int bits) {
  Quantizer q;
  q.bits = bits;
  if (points.empty()) return q;
  Vec3f lo = points[0], hi = points[0];
  for (const Vec3f& p : points) {
    lo = vmin(lo, p);
    hi = vmax(hi, p);
  }
  q.origin = lo;
  q.side = std::max({hi.x - lo.x, hi.y - lo.y, hi.z - lo.z});
  return q;
}

std::uint32_t Quantizer::quantize(float x, int axis) const {
  const double s = step();
  if (s <= 0) return 0;
  const double t = std::round((static_cast<double>(x) - static_cast<double>(origin[axis])) / s);
  if (t <= 0) return 0;
  if (t >= static_cast<double>(max_code())) return max_code();
  return static_cast<std::uint32_t>(t);
}

double Quantizer::max_error(std::span<const Vec3f> points) const {
  double e = 0;
  for (const Vec3f& p : points)
    for (int a = 0; a < 3; ++a)
      e = std::max(e, std::abs(static_cast<double>(dequantize(quantize(p[a], a), a)) - static_cast<double>(p[a])));
  return e;
}

int choose_bits(std::span<const Vec3f> points, double max_error) {
  Quantizer probe = Quantizer::fit(points, 24);
  int start = 1;
  if (probe.side > 0) {
    // Analytic first guess: step/2 <= E  <=>  2^Q - 1 >= side / (2E).
    const double need = static_cast<double>(probe.side) / (2.0 * max_error);
    while (start < 24 && static_cast<double>((1u << start) - 1u) < need) ++start;
  }
  for (int b = std::max(1, start - 1); b <= 24; ++b) {
    probe.bits = b;
    if (probe.max_error(points) <= max_error) return b;
  }
  return 24;
}

Result<int> resolve_bits(std::span<const Vec3f> points, int bits, double max_error) {
  if (max_error > 0) return choose_bits(points, max_error);
  if (bits < 1 || bits > 24)
    return make_error(ErrorCode::kInvalidInput, fmt::format("bits must be in 1..24 (got {})", bits));
  return bits;
}

}  // namespace tessera::codec
