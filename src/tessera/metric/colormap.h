// Colour ramps for per-vertex scalar values (the picture users look at for a distance map).
//
// Contract: ramp_color(t) maps t in [0, 1] (clamped; NaN maps to 0) to a blue -> cyan -> green -> yellow -> red
// ramp (hue 240 deg down to 0 deg, full saturation and value). apply_quality_colors() sets mesh.vertex_quality()
// to `values` and mesh.vertex_colors() to the ramp over [lo, hi] (values below lo are blue, above hi red; when
// hi <= lo every vertex at or above lo is red). Precondition: values.size() == mesh.num_vertices().
// Complexity O(V).
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "tessera/core/mesh.h"

namespace tessera::metric {

std::array<std::uint8_t, 3> ramp_color(double t);

void apply_quality_colors(Mesh& mesh, std::span<const float> values, double lo, double hi);

}  // namespace tessera::metric
