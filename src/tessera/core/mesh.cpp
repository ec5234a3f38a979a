// Mesh storage (CSR faces over flat position array) and validation.
#include "tessera/core/mesh.h"

#include <cmath>
#include <string>
#include <utility>

#include <fmt/format.h>

namespace tessera {

FaceId Mesh::add_face(std::span<const VertexId> vs) {
  indices_.insert(indices_.end(), vs.begin(), vs.end());
  face_begin_.push_back(static_cast<std::uint32_t>(indices_.size()));
  if (vs.size() != 3) all_triangles_ = false;
  return FaceId(static_cast<std::uint32_t>(face_begin_.size() - 2));
}

void Mesh::assign_triangles(std::vector<VertexId>&& corners) {
  indices_ = std::move(corners);
  const std::size_t n = indices_.size() / 3;
  std::vector<std::uint32_t> begin(n + 1);
  for (std::size_t f = 0; f <= n; ++f) begin[f] = static_cast<std::uint32_t>(3 * f);
  face_begin_ = std::move(begin);
  all_triangles_ = true;
}

void Mesh::clear() {
  positions_.clear();
  face_begin_.assign(1, 0);
  indices_.clear();
  quality_.clear();
  colors_.clear();
  all_triangles_ = true;
}

Box3 Mesh::bounding_box() const {
  Box3 b;
  if (positions_.empty()) return b;
  b.empty = false;
  b.min = b.max = positions_[0];
  for (const Vec3f& p : positions_) {
    b.min = vmin(b.min, p);
    b.max = vmax(b.max, p);
  }
  return b;
}

Status Mesh::validate() const {
  const std::size_t nv = positions_.size();
  for (std::size_t i = 0; i < nv; ++i) {
    if (!is_finite(positions_[i]))
      return make_error(ErrorCode::kInvalidInput, fmt::format("vertex {} has a non-finite coordinate", i));
  }
  for (std::size_t f = 0; f + 1 < face_begin_.size(); ++f) {
    const std::uint32_t b = face_begin_[f], e = face_begin_[f + 1];
    if (e - b < 3)
      return make_error(ErrorCode::kInvalidInput, fmt::format("face {} has {} corners (need at least 3)", f, e - b));
    for (std::uint32_t c = b; c < e; ++c) {
      if (indices_[c].value >= nv)
        return make_error(ErrorCode::kInvalidInput,
                          fmt::format("face {} references vertex {} but there are {} vertices", f,
                                      indices_[c].value, nv));
    }
  }
  if (!quality_.empty() && quality_.size() != nv)
    return make_error(ErrorCode::kInvalidInput, "vertex quality array size differs from vertex count");
  if (!colors_.empty() && colors_.size() != nv)
    return make_error(ErrorCode::kInvalidInput, "vertex colour array size differs from vertex count");
  return {};
}

}  // namespace tessera
