// Blue-to-red colour ramp for scalar fields on vertices.
//
// A piecewise-linear hue ramp (HSV with S = V = 1, hue from 240 deg at t = 0 to 0 deg at t = 1), the convention
// of Metro's and MeshLab's error maps but oriented so that small errors are blue and large errors red.
#include "tessera/metric/colormap.h"

#include <algorithm>
#include <cmath>

namespace tessera::metric {

std::array<std::uint8_t, 3> ramp_color(double t) {
  if (!(t > 0)) t = 0;  // also NaN
  if (t > 1) t = 1;
  // Four linear segments: blue -> cyan -> green -> yellow -> red.
  const double s = t * 4.0;
  double r = 0, g = 0, b = 0;
  if (s < 1) {
    r = 0, g = s, b = 1;
  } else if (s < 2) {
    r = 0, g = 1, b = 2 - s;
  } else if (s < 3) {
    r = s - 2, g = 1, b = 0;
  } else {
    r = 1, g = 4 - s, b = 0;
  }
  auto q = [](double x) { return static_cast<std::uint8_t>(std::lround(std::clamp(x, 0.0, 1.0) * 255.0)); };
  return {q(r), q(g), q(b)};
}

void apply_quality_colors(Mesh& mesh, std::span<const float> values, double lo, double hi) {
  const std::size_t n = std::min(values.size(), mesh.num_vertices());
  mesh.vertex_quality().assign(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(n));
  mesh.vertex_quality().resize(mesh.num_vertices(), 0.0f);
  auto& colors = mesh.vertex_colors();
  colors.resize(mesh.num_vertices());
  const double span = hi - lo;
  for (std::size_t i = 0; i < mesh.num_vertices(); ++i) {
    const double v = mesh.vertex_quality()[i];
    double t;
    if (span > 0) t = (v - lo) / span;
    else t = v >= lo ? 1.0 : 0.0;
    colors[i] = ramp_color(t);
  }
}

}  // namespace tessera::metric
