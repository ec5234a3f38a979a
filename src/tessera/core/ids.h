// Typed integer ids so that vertex, face and corner indices cannot be mixed up.
#pragma once

#include <cstdint>
#include <functional>
#include <limits>

namespace tessera {

template <class Tag>
struct Id {
  using value_type = std::uint32_t;
  static constexpr value_type kInvalid = std::numeric_limits<value_type>::max();

  value_type value = kInvalid;

  constexpr Id() = default;
  constexpr explicit Id(value_type v) : value(v) {}
  constexpr bool valid() const { return value != kInvalid; }
  constexpr value_type operator*() const { return value; }
  friend constexpr bool operator==(Id a, Id b) = default;
  friend constexpr auto operator<=>(Id a, Id b) = default;
};

struct VertexTag {};
struct FaceTag {};
struct CornerTag {};
struct EdgeTag {};

using VertexId = Id<VertexTag>;
using FaceId = Id<FaceTag>;
using CornerId = Id<CornerTag>;  // corner c of a triangle mesh: face c/3, local index c%3
using EdgeId = Id<EdgeTag>;

}  // namespace tessera

template <class Tag>
struct std::hash<tessera::Id<Tag>> {
  std::size_t operator()(tessera::Id<Tag> id) const noexcept { return std::hash<std::uint32_t>{}(id.value); }
};
