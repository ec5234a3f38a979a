// Context models of the guided codec's streams, shared bit for bit by guided_encoder.cpp and guided_decoder.cpp.
//
// A code (guided.h) is binarised as: is it 0? / is it 1 (boundary)? / is it 2? / k - 1 for code k + 2 (an
// adaptive Exp-Golomb integer). Contexts of the first bit (tuned on the dev corpus): how close the best
// candidate is (its key in 9 bands up to 0.75, or none), how sharp the free front corners at the gate's two
// ends are (the angles an Edgebreaker L or R would close; 3 classes each), whether the gate's two vertex
// occurrences already have more than one conquered triangle and, in positions-first mode, whether the best
// candidate is an unvisited vertex; those models start at P(0) = 0.85. The boundary bit sees whether the
// neighbouring front edges are boundary edges and the previous code; the rank, the prediction type.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "tessera/codec/guided/front.h"
#include "tessera/entropy/range_coder.h"

namespace tessera::codec::guided {

constexpr std::uint32_t kCodeRight = 0, kCodeBoundary = 1, kCodeOther = 2;
constexpr std::uint32_t kCosClasses = 10;  // 0: no candidate up to kContextCos, then rank-0 cosine bands
constexpr std::uint32_t kCntCap = 2;
constexpr std::uint32_t kCntCtx = (kCntCap + 1) * (kCntCap + 1);

inline std::uint32_t cos_class(double c) {
  if (c > 1.5) return 0;
  static constexpr double kEdges[8] = {-0.2, 0.1, 0.3, 0.42, 0.5, 0.56, 0.6, 0.68};
  std::uint32_t k = 1;
  for (double e : kEdges) k += c > e;
  return k;
}

// Classes of the two free front corners at the gate a -> b (each > 90 deg, 60..90, < 60): the angle at a between
// a->p and a->b, the angle at b between b->a and b->mm (p = the vertex before a on the loop, mm the one after b).
inline std::uint32_t corner_class(const IVec3& p, const IVec3& a, const IVec3& b, const IVec3& mm) {
  auto cosang = [](const IVec3& o, const IVec3& x, const IVec3& y) {
    double d = 0, lx = 0, ly = 0;
    for (int k = 0; k < 3; ++k) {
      const double u = static_cast<double>(x[k]) - o[k], v = static_cast<double>(y[k]) - o[k];
      d += u * v, lx += u * u, ly += v * v;
    }
    return lx > 0 && ly > 0 ? d / std::sqrt(lx * ly) : -1.0;
  };
  auto cls = [](double c) { return c < 0 ? 0u : (c < 0.5 ? 1u : 2u); };
  return 3 * cls(cosang(a, p, b)) + cls(cosang(b, a, mm));
}

struct CodeContext {
  std::uint32_t cos_class = 0, cnt_a = 0, cnt_b = 0;
  bool bnd_prev = false, bnd_next = false;
  bool best_is_point = false;  // positions-first: the rank-0 candidate is an unvisited vertex
  std::uint32_t corner = 0;    // corner_class(): 3 x (class at a) + (class at b)
  bool insert_predicted() const { return cos_class == 0 || cos_class > 7; }
};

struct CodeModel {
  entropy::BitModel is_right[2][9][kCosClasses][kCntCtx];
  entropy::BitModel is_boundary[2][2][2][2];
  entropy::BitModel is_other[kCosClasses][4];
  entropy::UIntModel<32, 2> rank[4];
  std::uint32_t prev = 0;  // previous code class: 0, 1, other

  CodeModel() {
    // Prior: the prediction is usually right (saves the learning cost of each context on small meshes).
    for (auto& a : is_right)
      for (auto& b : a)
        for (auto& c : b)
          for (auto& m : c) m.fast = m.slow = static_cast<std::uint16_t>(entropy::kProbOne * 0.85);
  }
  static std::uint32_t cap(std::uint32_t c) { return std::min(c, kCntCap); }
  entropy::BitModel& right_model(const CodeContext& c) {
    return is_right[c.best_is_point][c.corner][c.cos_class][cap(c.cnt_a) * (kCntCap + 1) + cap(c.cnt_b)];
  }
  std::uint32_t sum_class(const CodeContext& c) const { return std::min<std::uint32_t>((c.cnt_a + c.cnt_b) / 3, 3); }

  void encode(entropy::RangeEncoder& enc, std::uint32_t code, const CodeContext& c) {
    enc.encode(right_model(c), code != kCodeRight);
    if (code != kCodeRight) {
      enc.encode(is_boundary[prev == 1][c.bnd_prev][c.bnd_next][c.insert_predicted()], code != kCodeBoundary);
      if (code != kCodeBoundary) {
        enc.encode(is_other[c.cos_class][sum_class(c)], code != kCodeOther);
        if (code != kCodeOther) rank[c.insert_predicted() + 2 * c.best_is_point].encode(enc, code - 3);
      }
    }
    prev = std::min<std::uint32_t>(code, 2);
  }
  // Returns the code; codes above 2^32 - 4 cannot occur (the rank model is capped at 32 bits).
  std::uint64_t decode(entropy::RangeDecoder& dec, const CodeContext& c) {
    std::uint64_t code = kCodeRight;
    if (dec.decode(right_model(c))) {
      if (!dec.decode(is_boundary[prev == 1][c.bnd_prev][c.bnd_next][c.insert_predicted()])) {
        code = kCodeBoundary;
      } else if (!dec.decode(is_other[c.cos_class][sum_class(c)])) {
        code = kCodeOther;
      } else {
        code = static_cast<std::uint64_t>(rank[c.insert_predicted() + 2 * c.best_is_point].decode(dec)) + 3;
      }
    }
    prev = static_cast<std::uint32_t>(std::min<std::uint64_t>(code, 2));
    return code;
  }
};

// Side information in the connectivity stream.
struct SideModel {
  entropy::BitModel zip_left, zip_right;  // coded only when the chosen occurrence is the gate's loop neighbour
  entropy::BitModel glued;                // interleaved: a new vertex is a copy of an already decoded one
  entropy::UIntModel<32, 2> id;           // explicit final vertex ids (glued copies, positions-first seeds/escapes)
};

// Residuals of parallelogram-predicted positions, per axis, context = the activity (residual bit length) of
// the active triangle's vertices.
constexpr int kActivity = 8;
struct ResidualModel {
  entropy::SIntModel<25, 2> r[3][kActivity];
};

}  // namespace tessera::codec::guided
