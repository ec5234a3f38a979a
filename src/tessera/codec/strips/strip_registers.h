// The register machine shared by the strip coder and Deering's generalized triangle mesh: three vertex registers
// (a oldest, b middle, c newest) and a winding flag; a new vertex either replaces the oldest register (the plain
// strip step) or the middle one (a swap). Header-only, used by codec/strips/strip_coder.cpp and codec/gtm/gtm.cpp.
#pragma once

#include <array>
#include <cstdint>

namespace tessera::strips::detail {

using Tri = std::array<std::uint32_t, 3>;
inline constexpr std::uint32_t kNone = 0xFFFFFFFFu;

// Same triangle with the same orientation (equal up to a cyclic rotation).
inline bool same_oriented(const Tri& x, const Tri& y) {
  for (int r = 0; r < 3; ++r)
    if (x[0] == y[r] && x[1] == y[(r + 1) % 3] && x[2] == y[(r + 2) % 3]) return true;
  return false;
}

struct Regs {
  std::uint32_t a = kNone, b = kNone, c = kNone;
  bool flip = false;
  // The triangle the registers draw: (a,b,c), or (b,a,c) when flipped.
  Tri tri() const { return flip ? Tri{b, a, c} : Tri{a, b, c}; }
  Regs replace_oldest(std::uint32_t d) const { return {b, c, d, !flip}; }
  Regs replace_middle(std::uint32_t d) const { return {a, c, d, flip}; }
  Regs step(bool swap, std::uint32_t d) const { return swap ? replace_middle(d) : replace_oldest(d); }
};

// The third vertex of t once one copy of p and one of q are removed, or kNone when t lacks them.
inline std::uint32_t remaining(const Tri& t, std::uint32_t p, std::uint32_t q) {
  bool used[3] = {false, false, false};
  for (std::uint32_t want : {p, q}) {
    bool found = false;
    for (int k = 0; k < 3 && !found; ++k)
      if (!used[k] && t[k] == want) used[k] = found = true;
    if (!found) return kNone;
  }
  for (int k = 0; k < 3; ++k)
    if (!used[k]) return t[k];
  return kNone;
}

}  // namespace tessera::strips::detail
