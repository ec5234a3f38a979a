// verify_round_trip: the lossless test of the .tess codecs. Faces are canonicalised by their lexicographically
// smallest rotation (orientation kept), mapped to input ids, sorted and compared as multisets.
#include "tessera/codec/verify.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include <fmt/format.h>

#include "tessera/codec/quantization.h"

namespace tessera::codec {
namespace {

using Tri = std::array<std::uint32_t, 3>;

Tri canon(std::uint32_t a, std::uint32_t b, std::uint32_t c) {
  const Tri r0{a, b, c}, r1{b, c, a}, r2{c, a, b};
  return std::min({r0, r1, r2});
}

}  // namespace

Result<RoundTripReport> verify_round_trip(const Mesh& input, const Mesh& decoded,
                                          std::span<const std::uint32_t> decoded_to_input, int bits) {
  const std::size_t nv = input.num_vertices();
  if (decoded.num_vertices() != nv)
    return make_error(ErrorCode::kCorrupt, fmt::format("decoded {} vertices, input has {}", decoded.num_vertices(), nv));
  if (decoded.num_faces() != input.num_faces())
    return make_error(ErrorCode::kCorrupt,
                      fmt::format("decoded {} faces, input has {}", decoded.num_faces(), input.num_faces()));
  if (!decoded.all_triangles() || !input.all_triangles())
    return make_error(ErrorCode::kCorrupt, "a mesh has a face that is not a triangle");
  if (decoded_to_input.size() != nv)
    return make_error(ErrorCode::kCorrupt,
                      fmt::format("vertex map has {} entries for {} vertices", decoded_to_input.size(), nv));
  std::vector<std::uint8_t> seen(nv, 0);
  for (std::size_t i = 0; i < nv; ++i) {
    const std::uint32_t v = decoded_to_input[i];
    if (v >= nv) return make_error(ErrorCode::kCorrupt, fmt::format("vertex map: decoded {} -> {} out of range", i, v));
    if (seen[v]) return make_error(ErrorCode::kCorrupt, fmt::format("vertex map: input vertex {} decoded twice", v));
    seen[v] = 1;
  }
  RoundTripReport rep;
  const Quantizer q = Quantizer::fit(input.positions(), bits);
  rep.tolerance = q.step() / 2 * (1 + 1e-6) + 1e-6 * std::max(1.0, static_cast<double>(q.side));
  for (std::size_t i = 0; i < nv; ++i) {
    const Vec3f a = decoded.position(VertexId(static_cast<std::uint32_t>(i)));
    const Vec3f b = input.position(VertexId(decoded_to_input[i]));
    for (int k = 0; k < 3; ++k) {
      const double e = std::abs(static_cast<double>(a[k]) - static_cast<double>(b[k]));
      if (!(e <= rep.tolerance))
        return make_error(ErrorCode::kCorrupt, fmt::format("decoded vertex {} (input {}): coordinate {} off by {:.6g}, "
                                                           "tolerance {:.6g}", i, decoded_to_input[i], k, e, rep.tolerance));
      rep.max_coordinate_error = std::max(rep.max_coordinate_error, e);
    }
  }
  std::vector<Tri> a, b;
  a.reserve(input.num_faces());
  b.reserve(input.num_faces());
  for (std::size_t f = 0; f < input.num_faces(); ++f) {
    const auto t = input.triangle(FaceId(static_cast<std::uint32_t>(f)));
    a.push_back(canon(t[0].value, t[1].value, t[2].value));
    const auto u = decoded.triangle(FaceId(static_cast<std::uint32_t>(f)));
    for (const auto& v : u)
      if (v.value >= nv) return make_error(ErrorCode::kCorrupt, fmt::format("decoded face {} references vertex {}", f, v.value));
    b.push_back(canon(decoded_to_input[u[0].value], decoded_to_input[u[1].value], decoded_to_input[u[2].value]));
  }
  std::sort(a.begin(), a.end());
  std::sort(b.begin(), b.end());
  const auto [ia, ib] = std::mismatch(a.begin(), a.end(), b.begin(), b.end());
  if (ia != a.end() || ib != b.end()) {
    const bool in_input = ia != a.end() && (ib == b.end() || *ia < *ib);
    const Tri& t = in_input ? *ia : *ib;
    return make_error(ErrorCode::kCorrupt, fmt::format("face sets differ: triangle ({}, {}, {}) is {} the decoded mesh",
                                                       t[0], t[1], t[2],
                                                       in_input ? "in the input more often than in" : "in excess in"));
  }
  return rep;
}

}  // namespace tessera::codec
