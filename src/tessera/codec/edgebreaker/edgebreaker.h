// Edgebreaker connectivity + parallelogram-predicted geometry: the shared models of encoder and decoder.
//
// The encoder (encoder.cpp) and the decoder (decoder.cpp) run the same state machine over the boundary loops
// of the conquered region; everything that must match bit for bit between them (valence and symbol models, the
// gate rule) lives here.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <type_traits>
#include <vector>

#include "tessera/codec/prediction.h"
#include "tessera/codec/quantization.h"
#include "tessera/core/mesh.h"
#include "tessera/core/result.h"
#include "tessera/entropy/logistic.h"
#include "tessera/entropy/range_coder.h"

namespace tessera::codec::eb {

enum Symbol : std::uint32_t { kC = 0, kL = 1, kR = 2, kE = 3, kS = 4, kM = 5 };
constexpr std::uint32_t kNumSymbols = 6;
constexpr std::uint32_t kDummy = 0xFFFFFFFEu;  // final-id placeholder for a hole's dummy vertex

// Valence-aware symbol contexts (after Touma & Gotsman 1998 / Alliez & Desbrun 2001). Every vertex's valence in
// its closed piece is coded when the vertex is created; both sides then track per vertex the conquered triangles
// (`done`) and the occurrences on the boundary loops (`occ`). The remaining degree valence - done of the gate's
// two vertices predicts the symbol: a vertex with one triangle left and a single occurrence has its fan closed by
// this triangle (L for the gate's start a, R for its end b, E for both), otherwise the triangle is C (or S/M).
// Safety: the valences only choose contexts, forced symbols and the gate (edgebreaker's structural checks apply
// to every symbol as before), so whatever values a corrupt stream yields, the decoder stays within its invariants.
struct VertexState {
  std::uint32_t valence = 0, done = 0, occ = 0;
};

// Logistic mixing (after Mahoney's PAQ/lpaq mixers): the probabilities of several models of one binary decision
// are combined in the stretch domain with weights trained online by the coding error; squash() / kStretch
// (12-bit probabilities, integer only) are entropy/logistic.h's, shared with the geometry coder.
using entropy::kSquashKnots;
using entropy::kStretch;
using entropy::squash;

// One binary decision predicted by N warm models mixed with one weight set; used through the range coder's
// Model interface (p0() once, then update(bit)).
template <int N>
struct MixedBit {
  entropy::WarmBitModel* m[N];
  static constexpr std::int32_t kMaxWeight = 1 << 24;
  std::int32_t* w;  // the weight set, 16 fractional bits
  std::int32_t x[N] = {};
  std::int32_t p12 = 2048;
  std::uint32_t p0() {
    std::int64_t dot = 0;
    for (int i = 0; i < N; ++i) {
      x[i] = kStretch[m[i]->p0() >> 4];
      dot += static_cast<std::int64_t>(w[i]) * x[i];
    }
    p12 = squash(static_cast<std::int32_t>(dot >> 16));
    return static_cast<std::uint32_t>(std::clamp<std::int32_t>(p12 << 4, 64, 65536 - 64));
  }
  void update(int bit) {
    const std::int32_t err = ((bit ? 0 : 1) << 12) - p12;
    for (int i = 0; i < N; ++i) {
      w[i] = std::clamp(w[i] + ((x[i] * err) >> 11), -kMaxWeight, kMaxWeight);  // no overflow whatever the bits
      m[i]->update(bit);
    }
  }
};

constexpr std::uint32_t kRemCap = 3;  // remaining degrees 0..kRemCap (capped)
constexpr std::uint32_t kHitCtx = 2 * 2 * 2 * 2 * (kRemCap + 1) * (kRemCap + 1) * 4;
struct SymbolContext {
  std::uint32_t ctx = 0;    // (small loop, multi, closing p, closing mm, rem_a, rem_b, occ p > 1, occ mm > 1)
  std::uint32_t pred = kC;  // the symbol the remaining degrees predict: C, L, R or E
  std::uint32_t multi = 0;  // a gate vertex occurs more than once on the loops
  std::uint32_t small = 0;  // the loop has at most four nodes
  // For the symbols after a missed prediction (SymbolCoder::at computes their contexts only then).
  const VertexState *p = nullptr, *a = nullptr, *b = nullptr, *mm = nullptr;
  std::uint64_t loop_size = 0;
  std::size_t stack_depth = 0;
};
inline std::uint32_t remaining(const VertexState& x) {
  return std::min(x.valence > x.done ? x.valence - x.done : 0u, kRemCap);
}
// A loop vertex whose fan the next triangle at it closes: one triangle left, one occurrence on the loops.
inline bool is_ear(const VertexState& x) { return x.occ == 1 && x.valence <= x.done + 1; }
// The gate the traversal takes before each triangle (after Alliez & Desbrun's rule of conquering the most
// constrained vertex first): the current gate a -> b, unless b's successor mm is an ear (then b -> mm, whose
// triangle closes mm: R) or a's predecessor p is (then p -> a, whose triangle closes p: L). Closing ears
// first avoids most of the splits the plain Edgebreaker order makes next to the gate.
template <class Ear>
inline std::uint32_t ear_gate(std::uint32_t gate, const std::uint32_t* next, const std::uint32_t* prev, Ear ear) {
  if (ear(next[next[gate]])) return next[gate];
  if (ear(prev[gate])) return prev[gate];
  return gate;
}
// Gate a -> b on the loop p -> a -> b -> mm of `loop_size` nodes. A loop neighbour with one triangle left (p or
// mm) hints at a split right next to the gate (T = (b, a, next(mm)) when b has two triangles left, and
// symmetrically); on a loop of four nodes or fewer S and M are much more frequent (the rims of handles).
inline SymbolContext symbol_context(const VertexState& p, const VertexState& a, const VertexState& b,
                                    const VertexState& mm, std::uint64_t loop_size, std::size_t stack_depth) {
  const std::uint32_t ra = remaining(a), rb = remaining(b);
  SymbolContext c;
  c.multi = (a.occ > 1 || b.occ > 1) ? 1u : 0u;
  c.pred = ra <= 1 ? (rb <= 1 ? kE : kL) : (rb <= 1 ? kR : kC);
  const std::uint32_t cp = is_ear(p), cm = is_ear(mm);
  const std::uint32_t op = p.occ > 1, om = mm.occ > 1;
  c.small = loop_size <= 4 ? 1u : 0u;
  c.ctx = (((((c.small * 2 + c.multi) * 2 + cp) * 2 + cm) * (kRemCap + 1) + ra) * (kRemCap + 1) + rb) * 4 + op * 2 + om;
  c.p = &p, c.a = &a, c.b = &b, c.mm = &mm;
  c.loop_size = loop_size;
  c.stack_depth = stack_depth;
  return c;
}

// CLERS(+M) symbols: nothing for a forced symbol, else one decision "is it the predicted symbol?" in the
// context above, then, if not, the other five symbols in a fixed order per predicted symbol, each "is it X?"
// mixing four models (contexts with the predicted symbol and the position: (multi, small loop), (multi, ra5,
// rb5), (size8, stack3), occ4; one weight set per predicted symbol and position).
struct SymbolCoder {
  static constexpr std::uint32_t kOrder[4][5] = {
      {kS, kR, kL, kE, kM},  // predicted C
      {kC, kS, kR, kE, kM},  // predicted L
      {kC, kS, kL, kE, kM},  // predicted R
      {kC, kS, kL, kR, kM},  // predicted E
  };
  static constexpr int kRestModels = 4;
  entropy::WarmBitModel hit[kHitCtx];
  entropy::WarmBitModel rest0[4][4][2][2], rest1[4][4][2][6][6], rest2[4][4][9][4], rest3[4][4][16];
  std::int32_t weights[4][4][kRestModels];
  SymbolCoder() {
    for (auto& a : weights)
      for (auto& b : a)
        for (auto& x : b) x = 65536 / kRestModels;
  }
  // Contexts of the chain after a missed prediction: remaining degrees of a and b capped at 5, loop size / 5
  // capped at 8, stack depth capped at 3, the occurrence pattern (> 1) of p, a, b, mm.
  struct RestContext {
    std::uint32_t ra5, rb5, size8, stack3, occ4;
  };
  static RestContext rest_context(const SymbolContext& c) {
    auto rem5 = [](const VertexState& x) { return std::min(x.valence > x.done ? x.valence - x.done : 0u, 5u); };
    const std::uint32_t occ4 = (((c.p->occ > 1) * 2u + (c.a->occ > 1)) * 2u + (c.b->occ > 1)) * 2u + (c.mm->occ > 1);
    return {rem5(*c.a), rem5(*c.b), static_cast<std::uint32_t>(std::min<std::uint64_t>(c.loop_size, 40) / 5),
            static_cast<std::uint32_t>(std::min<std::size_t>(c.stack_depth, 3)), occ4};
  }
  MixedBit<kRestModels> at(const SymbolContext& c, const RestContext& r, std::uint32_t i) {
    MixedBit<kRestModels> b;
    b.m[0] = &rest0[c.pred][i][c.multi][c.small];
    b.m[1] = &rest1[c.pred][i][c.multi][r.ra5][r.rb5];
    b.m[2] = &rest2[c.pred][i][r.size8][r.stack3];
    b.m[3] = &rest3[c.pred][i][r.occ4];
    b.w = weights[c.pred][i];
    return b;
  }
  // With single occurrences, exact valences force a predicted L, R or E: nothing is coded for it.
  static bool forced(const SymbolContext& c) { return !c.multi && c.pred != kC; }
  // Returns false if `s` contradicts a forced symbol (valences that do not match the mesh).
  bool encode(entropy::RangeEncoder& enc, std::uint32_t s, const SymbolContext& c) {
    if (forced(c)) return s == c.pred;
    enc.encode(hit[c.ctx], s != c.pred);
    if (s == c.pred) return true;
    const std::uint32_t* order = kOrder[c.pred];
    const RestContext r = rest_context(c);
    for (std::uint32_t i = 0; i < 4; ++i) {
      auto b = at(c, r, i);
      enc.encode(b, s != order[i]);
      if (s == order[i]) break;
    }
    return true;
  }
  std::uint32_t decode(entropy::RangeDecoder& dec, const SymbolContext& c) {
    if (forced(c) || !dec.decode(hit[c.ctx])) return c.pred;
    const std::uint32_t* order = kOrder[c.pred];
    const RestContext r = rest_context(c);
    for (std::uint32_t i = 0; i < 4; ++i) {
      auto b = at(c, r, i);
      if (!dec.decode(b)) return order[i];
    }
    return order[4];
  }
};

// Contexts of a new vertex's valence, one per mixed model (ValenceCoder::context).
constexpr int kValenceModels = 6;
struct ValenceContext {
  std::uint32_t c[kValenceModels] = {};
  std::uint32_t apm = 3;  // secondary estimation context: the deviation sum clamped to -3..3, plus 3
};

// Secondary estimation (an adaptive probability map, as in Mahoney's lpaq): entropy::ApmTable refines the mixed
// probability per context; the coded probability averages the two.
using entropy::ApmTable;
template <int N>
struct RefinedBit {
  MixedBit<N> mix;
  ApmTable* apm;
  std::int32_t knot = 0;
  std::uint32_t p0() {
    mix.p0();  // sets mix.p12, the mixer's own 12-bit estimate
    const std::int32_t pa = apm->at(kStretch[static_cast<std::size_t>(mix.p12)], knot);
    return static_cast<std::uint32_t>(std::clamp<std::int32_t>((mix.p12 * 16 + pa) / 2, 64, 65536 - 64));
  }
  void update(int bit) {
    apm->update(knot, bit, 6);
    mix.update(bit);
  }
};

// Valence of a new vertex. Real vertices: "6?", then "> 6?", then unary up (7..14, escape to an integer model)
// or down (5, 4, 3, else 2); each of these decisions mixes six models (MixedBit, one weight set per decision)
// whose contexts come from the valences around the gate (context()). Dummy vertices (hole size; the decoder
// knows them from their is-dummy flag) with their own integer model.
struct ValenceCoder {
  static constexpr std::uint32_t kSeedCtx = 18;
  static constexpr std::uint32_t kNumCtx[kValenceModels] = {19, 55, 55, 23, 51, 2};
  static constexpr std::uint32_t kMaxCtx = 55;
  static constexpr std::uint32_t kUp = 8;
  static constexpr std::uint32_t kDecisions = 2 + kUp + 3;  // is6, above, up[kUp], down[3]
  entropy::WarmBitModel bits[kValenceModels][kMaxCtx][kDecisions];  // [model][context][decision]
  std::int32_t weights[kDecisions][kValenceModels];
  ApmTable apm[7][kDecisions];
  // "Is the new vertex a hole's dummy vertex?", coded before a C vertex's valence while dummy vertices remain
  // to be found (their count opens the stream) and neither a nor b is one (dummies are never adjacent).
  entropy::WarmBitModel hole;
  entropy::UIntModel<32, 2, entropy::WarmBitModel> big, dummy;
  ValenceCoder() {
    for (auto& d : weights)
      for (auto& x : d) x = 65536 / kValenceModels;
  }
  static std::uint32_t cat(std::uint32_t x) { return x < 6 ? 0u : x == 6 ? 1u : 2u; }
  static ValenceContext seed_context() { return {{kSeedCtx, 54, 54, 22, 50, 1}}; }
  // Context of a vertex created on gate (a, b) of the loop p -> a -> b -> mm; t, tp, tm: the vertices opposite
  // the loop edges a->b, p->a and b->mm in their decoded triangles; `touches_dummy`: a or b is a hole's dummy
  // vertex. Models: (a, b), (a, b, t), (p, mm, t) in valence classes (< 6, 6, > 6); the sum of the seven
  // valences' deviations from 6 (clamped to -5..5); (a, b) with valences 4..8; no context.
  static ValenceContext context(std::uint32_t vp, std::uint32_t va, std::uint32_t vb, std::uint32_t vmm,
                                std::uint32_t vt, std::uint32_t vtp, std::uint32_t vtm, bool touches_dummy) {
    const std::uint32_t d = touches_dummy ? 1u : 0u;
    const std::uint32_t s = cat(va) * 3 + cat(vb);
    std::int32_t dev = 0;
    for (const std::uint32_t x : {vp, va, vb, vmm, vt, vtp, vtm}) dev += static_cast<std::int32_t>(std::min(x, 64u)) - 6;
    const std::uint32_t sum = static_cast<std::uint32_t>(std::clamp(dev, -5, 5) + 5);
    const std::uint32_t fa = std::clamp(va, 4u, 8u) - 4, fb = std::clamp(vb, 4u, 8u) - 4;
    return {{d * 9 + s, d * 27 + s * 3 + cat(vt), d * 27 + (cat(vp) * 3 + cat(vmm)) * 3 + cat(vt), d * 11 + sum,
             d * 25 + fa * 5 + fb, 0},
            static_cast<std::uint32_t>(std::clamp(dev, -3, 3) + 3)};
  }
  // The models of one vertex's decisions: per mixed model its context's row, the map row.
  struct Rows {
    entropy::WarmBitModel* m[kValenceModels];
    ApmTable* apm;
  };
  Rows rows(const ValenceContext& c) {
    Rows r;
    for (int i = 0; i < kValenceModels; ++i) r.m[i] = bits[i][c.c[i]];
    r.apm = apm[c.apm];
    return r;
  }
  RefinedBit<kValenceModels> at(const Rows& r, std::uint32_t k) {
    RefinedBit<kValenceModels> b;
    for (int i = 0; i < kValenceModels; ++i) b.mix.m[i] = r.m[i] + k;
    b.mix.w = weights[k];
    b.apm = r.apm + k;
    return b;
  }
  template <class Enc>
  void put(Enc& enc, const Rows& r, std::uint32_t k, int bit) {
    auto b = at(r, k);
    enc.encode(b, bit);
  }
  template <class Dec>
  int get(Dec& dec, const Rows& r, std::uint32_t k) {
    auto b = at(r, k);
    return dec.decode(b);
  }
  void encode(entropy::RangeEncoder& enc, std::uint32_t v, bool is_dummy, const ValenceContext& c) {
    if (is_dummy) {
      dummy.encode(enc, v - 2);
      return;
    }
    const Rows r = rows(c);
    put(enc, r, 0, v != 6);
    if (v == 6) return;
    put(enc, r, 1, v > 6);
    if (v > 6) {
      for (std::uint32_t i = 0; i < kUp; ++i) {
        put(enc, r, 2 + i, v != 7 + i);
        if (v == 7 + i) return;
      }
      big.encode(enc, v - 7 - kUp);
      return;
    }
    for (std::uint32_t i = 0; i < 3; ++i) {
      put(enc, r, 2 + kUp + i, v != 5 - i);
      if (v == 5 - i) return;
    }
  }
  std::uint32_t decode(entropy::RangeDecoder& dec, bool is_dummy, const ValenceContext& c) {
    if (is_dummy) return 2 + std::min(dummy.decode(dec), 1u << 30);
    // On a local copy of the decoder (registers across the decisions, as UIntModel::decode does).
    entropy::RangeDecoder d = dec;
    const std::uint32_t v = decode_real(d, rows(c));
    dec.take_state(d);
    return v;
  }

 private:
  std::uint32_t decode_real(entropy::RangeDecoder& d, const Rows& r) {
    if (!get(d, r, 0)) return 6;
    if (get(d, r, 1)) {
      for (std::uint32_t i = 0; i < kUp; ++i)
        if (!get(d, r, 2 + i)) return 7 + i;
      return 7 + kUp + std::min(big.decode_local(d), 1u << 30);
    }
    for (std::uint32_t i = 0; i < 3; ++i)
      if (!get(d, r, 2 + kUp + i)) return 5 - i;
    return 2;
  }
};

// A loop vertex that can be the third vertex of an S or M triangle: that triangle lies strictly inside one of the
// vertex's unconquered wedges (neither of its edges at the vertex is on a loop), so at least three triangles are
// left at the vertex (counting the gate's a and b as already holding the new triangle). S/M offsets count only
// these loop nodes.
inline bool split_candidate(const VertexState& x) { return x.valence > x.done && x.valence - x.done >= 3; }

// Extra payload of S and M symbols (loop offsets, stack index). The direction and the offset have contexts from
// the size of the loop the offset walks (S: the current loop, M: the stacked one).
struct OffsetCoder {
  entropy::WarmBitModel dir_models[9];
  entropy::UIntModel<32, 2, entropy::WarmBitModel> offsets[5];
  entropy::UIntModel<32, 1, entropy::WarmBitModel> stack_index;
  // bit_length(min(loop size, 255)): 0..8
  static int size_bits(std::uint64_t loop_size) {
    return entropy::bit_length(static_cast<std::uint32_t>(std::min<std::uint64_t>(loop_size, 255)));
  }
  entropy::WarmBitModel& dir(std::uint64_t loop_size) { return dir_models[size_bits(loop_size)]; }
  entropy::UIntModel<32, 2, entropy::WarmBitModel>& offset(std::uint64_t loop_size) {
    return offsets[size_bits(loop_size) / 2];
  }
  // Bounds from the two halves of the loop the offset walks (the encoder takes the direction with fewer nodes,
  // so v lies in the half of its direction): both sides count the split candidates of a half when it has at
  // most kHalfCap nodes (kUnbounded otherwise, bounding the extra walk per S/M). A half without candidates forces
  // the direction bit, and the offset j < bound is coded truncated: no prefix stop bit at the bound's bit length,
  // no mantissa bit that the bound forces to 0.
  static constexpr std::uint64_t kHalfCap = 64;
  static constexpr std::uint64_t kUnbounded = ~std::uint64_t{0};
  // Candidates among `len` nodes from x on, stepping with `step` (next or prev links); `cand(node)`.
  template <class Cand>
  static std::uint64_t half_candidates(std::uint32_t x, const std::uint32_t* step, std::uint64_t len, Cand cand) {
    if (len > kHalfCap) return kUnbounded;
    std::uint64_t c = 0;
    for (std::uint64_t i = 0; i < len; ++i, x = step[x]) c += cand(x) ? 1u : 0u;
    return c;
  }
  // (Also the stack index, below the stack's depth.)
  template <class U>
  static void encode_offset(entropy::RangeEncoder& enc, U& u, std::uint32_t j, std::uint64_t bound) {
    constexpr int kA = static_cast<int>(std::extent_v<decltype(U::mantissa), 1>);
    if (bound > (std::uint64_t{1} << 32)) return u.encode(enc, j);  // kUnbounded
    const std::uint64_t top = bound - 1;  // j <= top
    const int kk = entropy::bit_length(static_cast<std::uint32_t>(top)), k = entropy::bit_length(j);
    for (int i = 0; i < k; ++i) enc.encode(u.prefix[i], 1);
    if (k < kk) enc.encode(u.prefix[k], 0);
    std::uint64_t v = 1;
    for (int pos = k - 2, i = 0; pos >= 0; --pos, ++i) {
      if (k == kk && (((v << 1) | 1) << pos) > top) {
        v <<= 1;  // forced 0
        continue;
      }
      const int bit = static_cast<int>((j >> pos) & 1u);
      if (i < kA) enc.encode(u.mantissa[k][i], bit);
      else enc.encode_direct(static_cast<std::uint32_t>(bit), 1);
      v = (v << 1) | static_cast<std::uint64_t>(bit);
    }
  }
  // The inverse; with a bound the result is below it whatever the bits.
  template <class U>
  static std::uint64_t decode_offset(entropy::RangeDecoder& dec, U& u, std::uint64_t bound) {
    constexpr int kA = static_cast<int>(std::extent_v<decltype(U::mantissa), 1>);
    if (bound > (std::uint64_t{1} << 32)) return u.decode(dec);
    const std::uint64_t top = bound - 1;
    const int kk = entropy::bit_length(static_cast<std::uint32_t>(top));
    int k = 0;
    while (k < kk && dec.decode(u.prefix[k])) ++k;
    if (k == 0) return 0;
    std::uint64_t v = 1;
    for (int pos = k - 2, i = 0; pos >= 0; --pos, ++i) {
      if (k == kk && (((v << 1) | 1) << pos) > top) {
        v <<= 1;
        continue;
      }
      const int bit = i < kA ? dec.decode(u.mantissa[k][i]) : static_cast<int>(dec.decode_direct(1));
      v = (v << 1) | static_cast<std::uint64_t>(bit);
    }
    return v;
  }
};

// Glued copies of non-manifold vertices (format.md §5): while copies remain, every new real vertex codes "is it
// a copy?" and a copy its representative's final id.
struct GlueCoder {
  entropy::WarmBitModel is_glued;
  entropy::UIntModel<32, 2, entropy::WarmBitModel> rep;
};

// All the adaptive state of the connectivity stream (apart from the header's counts and the degenerate faces'
// ids): each coding run starts from the trained priors (conn_priors.h, apply_priors) rather than from 1/2.
struct ConnModels {
  SymbolCoder sym;
  OffsetCoder off;
  ValenceCoder val;
  GlueCoder gc;
  // Visits every binary model and every mixer weight in one fixed order (the order of the prior tables):
  // bit(WarmBitModel&), weight(std::int32_t&). (The valence maps' knots start untrained: trained knots gained
  // 24 bits over the corpus for an 18 KB table.)
  template <class Bit, class Weight>
  void visit(Bit&& bit, Weight&& weight) {
    auto each = [](auto& self, auto& x, auto& f) -> void {
      if constexpr (std::is_array_v<std::remove_reference_t<decltype(x)>>) {
        for (auto& y : x) self(self, y, f);
      } else {
        f(x);
      }
    };
    auto uint = [&](auto& u) { each(each, u.prefix, bit), each(each, u.mantissa, bit); };
    each(each, sym.hit, bit), each(each, sym.rest0, bit), each(each, sym.rest1, bit), each(each, sym.rest2, bit);
    each(each, sym.rest3, bit), each(each, sym.weights, weight);
    each(each, off.dir_models, bit);
    for (auto& u : off.offsets) uint(u);
    uint(off.stack_index);
    each(each, val.bits, bit), each(each, val.weights, weight);
    bit(val.hole), uint(val.big), uint(val.dummy);
    bit(gc.is_glued), uint(gc.rep);
  }
};
// Sets `m` to the trained priors (conn_priors.h): per binary model its initial probability, the mixer weights.
void apply_priors(ConnModels& m);
// The same from given tables (the trainer's; models beyond a table's end keep their state).
void apply_priors(ConnModels& m, std::span<const std::int8_t> bits, std::span<const std::int32_t> weights);

// --- entry points ---

struct EncodedStreams {
  std::string connectivity, geometry;  // the counts open the connectivity section (format.md §5)
  std::vector<std::uint32_t> final_to_input;  // decoded vertex id -> input vertex id
};

// Encodes a triangle mesh (all faces triangles, validated) with positions quantized by `quant`; threads > 1 lets
// the geometry encoder use a second thread (the streams do not depend on it).
Result<EncodedStreams> encode(const Mesh& mesh, const Quantizer& quant, unsigned threads = 1);
// The same from the connectivity models' state `models` (instead of the priors), which it leaves as the coding
// ends: for the prior trainer (bench/bench_conn_priors.cpp). Only the decoder of the default path reads the streams.
Result<EncodedStreams> encode(const Mesh& mesh, const Quantizer& quant, unsigned threads, ConnModels& models);

struct DecodeLimits {
  std::uint64_t num_vertices = 0;  // exact final counts announced by the container header
  std::uint64_t num_faces = 0;
};

// The decoded topology: `corners` holds the triangles as a flat corner array (triangle f = corners[3f .. 3f+3);
// non-degenerate faces in traversal order, then the degenerate ones; final vertex ids; no face offsets, so that
// the decoder adds them only once the opposite table is freed: Mesh::assign_triangles), `opposite` the opposite
// corner of every corner of the first `manifold_faces` faces (kNone across a cut or a hole), for the geometry
// predictor.
struct Connectivity {
  std::vector<VertexId> corners;
  std::vector<std::uint32_t> opposite;
  std::uint64_t num_vertices = 0;  // including isolated vertices
  std::uint64_t manifold_faces = 0;
};

Result<Connectivity> decode_connectivity(std::span<const std::uint8_t> connectivity, const DecodeLimits& limits);

Result<Mesh> decode(std::span<const std::uint8_t> connectivity, std::span<const std::uint8_t> geometry,
                    const Quantizer& quant, const DecodeLimits& limits);

}  // namespace tessera::codec::eb
