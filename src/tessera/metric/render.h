// A small software rasteriser for pictures of meshes (colour-mapped distance maps in the README and reports).
//
// Contract:
// - render_mesh draws the faces of `mesh` (fan-triangulated) with a z-buffer, orthographic projection along
//   the chosen view axis, the mesh scaled to fit the image with a margin. Colours: the mesh's vertex colours
//   interpolated across each triangle (Gouraud) when present, light grey otherwise; shading is two-sided
//   Lambert with a headlight (interpolated area-weighted vertex normals when options.smooth, face normals
//   otherwise). A mesh without faces is drawn as one pixel per vertex.
// - Errors: width/height outside [1, 16384], invalid mesh (validate()) -> kInvalidInput.
// - encode_png: 8-bit RGB PNG in memory (libpng); kInternal if libpng fails.
// Complexity: O(V + F + pixels covered).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "tessera/core/mesh.h"
#include "tessera/core/result.h"

namespace tessera::metric {

enum class View { kX, kY, kZ, kIso };

struct RenderOptions {
  int width = 800;
  int height = 800;
  View view = View::kZ;  // look along -axis (kIso: along -(1,1,1), y up)
  bool smooth = true;
  std::array<std::uint8_t, 3> background{255, 255, 255};
};

struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;  // row-major, top row first, 3 bytes per pixel
};

Result<Image> render_mesh(const Mesh& mesh, const RenderOptions& options = {});
Result<std::string> encode_png(const Image& image);

}  // namespace tessera::metric
