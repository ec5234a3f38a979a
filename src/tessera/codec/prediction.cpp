// Multi-parallelogram position prediction in a greedy coding order, with per-vertex parallelogram selection and
// context-modelled residuals.
//
// The parallelogram rule (Touma & Gotsman, "Triangle mesh compression", GI 1998) predicts a vertex across an
// edge of an already decoded triangle as x + y - z. Like Draco's multi-parallelogram predictor (and Cohen-Or et
// al. 2002's averaging over several neighbouring triangles), the whole connectivity is decoded first and the
// prediction averages every parallelogram available when vertex v is reached, walking v's fan through the
// opposite-corner table. Departures, each measured on the dev corpus (docs/format.md, docs/bench.md):
// - Coding order: not vertex id order but greedy (a bucket queue): the vertex with the most parallelograms
//   available is coded next, first in first out among equals. The residual shrinks with the number of
//   parallelograms averaged (bunny: mean |r| 8.7 / 5.9 / 4.6 steps with 1 / 2 / 3), and the greedy order turns
//   most one-parallelogram vertices of the id order into two-parallelogram ones (−3.3 % bytes).
// - Selection: for 2..4 parallelograms the encoder may use any non-empty subset, chosen by the coded size under
//   the current model states (+ a 1-bit bias towards "all"), and sends "all?" plus the subset (adaptive, one
//   context per count) — the idea of Draco's
//   constrained multi-parallelogram, which drops parallelograms across creases: CAD-like meshes (fandisk,
//   cheese, horizons) gain most. Corpus: −1.5 % with an Exp-Golomb length estimate of the residual cost,
//   −2.9 % with the exact cost under the current model states.
// - Residual contexts: the axis most aligned with the summed normal of the parallelogram triangles is coded first
//   with its own models, the two tangential axes share theirs; the context of an axis is the mean residual bit
//   length of the neighbours used, blended (2:1) with the largest bit length among the axes already coded.
// - Residual frame: per mesh (one bit; the encoder codes the first max(512, V/64) vertices in the world frame,
//   rotated, and rotated with the blend below, and keeps the smallest), the residual is either coded on the world axes as above or rotated first so that the summed
//   normal maps onto +x: two plane rotations, each three integer lifting shears (the reversible rotation by
//   lifting of Daubechies & Sweldens 1998), so the decoder inverts it exactly; slot 0 is then the normal part,
//   slots 1-2 the tangential part, and the activities and contexts are per slot. Smooth organic meshes gain
//   (bunny -7.4 %); CAD meshes with axis-aligned faces keep the world axes. Corpus -3.6 %.
// - Blend (rotated frame only): slot j's residual is coded minus w_j/32 times slot j of (M - P), M = the mean of
//   the coded edges' midpoints, P the (selected) parallelogram mean; one weight for the normal slot and one for
//   the tangential slots per class (parallelogram count 1 and 2, each split by v's fan size <= 5, 6, >= 7, as
//   the parallelogram's overshoot depends on the valence; count 3; count 4+), chosen by the encoder (the w minimising an
//   Exp-Golomb-like cost over the mesh) and sent in 6 bits each: a per-mesh correction of the parallelogram's
//   curvature overshoot (normal) and of its tangential spread (Cohen-Or et al. 2002, Vasa & Brunnett 2013 note
//   the tangential part is the poorly predicted one). Corpus -1.2 % over the rotation with count classes only,
//   the fan-size split -0.4 % more. Least-squares weights
//   lost (cheese +34 %: mostly-zero residuals with large ones at creases), and so did the fitted blend in the
//   world frame of the CAD meshes (cheese +3 %). Also tried and dropped: a third rotation aligning slot 1 with
//   the first parallelogram's edge, with per-slot models (+0.25 %); world axes for near-axis-aligned normals
//   (lost on every threshold); v's own coded faces (at P) in the normal estimate (+0.1 %); the tangential slots
//   sharing one context (+0.13 %); blend classes split by midpoint count (+0.03 %).
// - Snap (world frame, i.e. the CAD meshes): axis-aligned faces repeat coordinates exactly, so a slot first codes
//   "x = P?" (context: whether P equals a coded neighbour's coordinate on that axis), then "x equals another
//   neighbour's coordinate?" and which one (rank by distance to P), else the non-zero residual. Cheese -13 %.
// - Sign context: a residual's sign is coded by the neighbours' mean sign in the same slot (9 classes): the
//   normal slot's sign follows the local convexity, which the per-mesh blend only corrects on average.
//   Corpus -1.5 % (knot1, mushroom -8 %).
// - Mixing: the residual's length decisions and adaptive mantissa bits are coded with the mean probability of the
//   activity-context model and a partner indexed by v's fan size and the parallelograms' spread in that slot
//   (the sum of |slot of (p_i - p_0)| over the first 4, a direct estimate of the residual scale), both adapting
//   (linear mixing with fixed weights, as in the PAQ family's model averaging, Mahoney 2005, without learned
//   weights). Corpus 166320 -> 164067 B (-1.35 %; cheese -4.6 %, mushroom -1.0 %, bunny -0.7 %, bones -0.8 %),
//   decode +6 % instructions. Measured alternatives (corpus bytes): the spread folded into the activity context
//   instead (2:1) 166035; a 2-D activity x spread context without mixing 166150; a partner by spread alone
//   164630, by activity x spread 164886, by spread and n >= 3 +-0; the opposite edge length as the spread of
//   one-parallelogram vertices +134; the length models also split by parallelogram count 1/2/3+ +90..+110;
//   weights 3:1 / 1:3 instead of 1:1 +250 / +400; the mantissa bits unmixed +560, only lengths < 7 mixed +80;
//   a two-estimator partner +32 (and slower); max-min instead of the mean deviation +120..+150; one spread class for
//   all slots +340; deviations from P instead of from p_0 -14 (one more rotation per vertex); the sign mixed with a
//   partner by the sign and size of the blend direction U +437. Snap's zero and hit bits mixed the same way
//   (partner by spread class): cheese -0.8 %, corpus 164067 -> 163930; a separate class for spread 0: -19 more.
//   Also measured from 163930: logistic mixing (stretch / squash tables, weights per slot kind and decision
//   learned online at rate 2^-16, lpaq-style) 163337 (-0.36 %) but decode +20 % instructions on bunny, +28 % on
//   bones; its weights also per spread class 163509; the partner's weight growing with its count (0, 1/4, 1/2)
//   -27; half-bit spread classes -28; fan-size classes from 3 instead of 0 +26.
//   Measured in session 7 from 162529 and not landed (decode speed is the weaker target): SSE (an adaptive
//   probability map, Mahoney's lpaq1 2007) refining the mixed length decisions 2..11, a 64-entry row per slot
//   kind x fan size x position indexed by the quantised stretch of p, output the mean: 162341 (-0.12 %) at
//   +3.8 % decode instructions on bunny00 (+6.6 % in the geometry functions); lpaq's interpolated 33-entry form
//   162226 (-0.19 %) at +10 %; all positions 0..11 162304. Bias cancellation (error feedback, Wu & Memon's
//   CALIC 1997, the LOCO-I bias correction) of the normal slot, a running mean per blend class x sign class
//   subtracted from the prediction: 164380..165681 (lost: the per-class blend already removes the mean
//   overshoot and the sign context the local skew); a LOCO-I-like median tracker 163071..163957.
// - Logistic mixing and SSE (session 10; the linear mean above was the format until then): the mixed decisions
//   are combined in the logistic domain (entropy/logistic.h's integer stretch / squash, shared with the
//   connectivity's valence mixer; Mahoney's lpaq1 2007), d = w_a st(p_a) + w_b st(p_b): weights fixed at 1/2, 1/2
//   for length positions 0-1, the mantissa bits and snap's bits (FMix), learned online (rate 2^-12 of stretch x
//   error, one pair per slot kind and position, starting at 1/2, 1/2) for length positions 2..11 (LMix); every
//   length decision 0..7 is then refined by an adaptive probability map (lpaq's 33-knot interpolated APM,
//   indexed by d) per slot kind x clamp(fan size, 3, 7) x the neighbours' activity ctx_j x position, coded
//   p = 1/4 mixer + 3/4 map, the nearer knot moving 2^-6 of the error. Corpus 156972 -> 156181 B (-0.50 %;
//   knot1 -1.9 %, cheese -1.7 %, mushroom -1.4 %, mannequin-devil -0.8 %, bunny00 -0.14 %, bones -0.03 %, cow
//   +0.03 %, elephant-with-holes +0.04 %), the 14 held-out CGAL meshes of the priors (docs/format.md §7)
//   76549 -> 76276 B (-0.36 %). The priors are unchanged (a model's own state does not depend on the mixer;
//   bench/train_priors rerun with this mixer, map rate 2^-7: dev geometry +4 B against the committed table).
//   The lead then cut the maps from 101 KB to 42 KB (fan sizes below 3 sharing the row of 3, positions 8..11
//   unrefined; corpus total unchanged at 156043 B: bones -1 B, cheese +1 B), which brought bunny00's decode
//   peak from 2.010x back to 1.971x the mesh (bench_codecs; 1.94x before the maps).
//   Decode instructions (callgrind, tessera decode): bunny00 237.0M -> 264.3M (+11.5 %), cow 19.77M -> 23.75M
//   (+20.1 %). Measured (corpus bytes, map rate 2^-7 unless said): the landed mixers with map rate 2^-7 156206
//   (held-out 76292), 2^-5 156291, 2^-8 156264, share 1/2 156271, share 1 at 2^-6 156236; everything learned (also positions 0-1, mantissas, snap) 156165 at +17.5 % / +27.9 %
//   decode instructions; learned mantissas too 156165 at +13.9 % / +23.8 %; all fixed 156307 at +10.0 % /
//   +16.2 % (the learned weights stay within ~10 % of 1/2: most of the gain is the logistic average itself);
//   learning positions 0..11 156217, 4..11 156242, 0..3 156285 (mantissas and snap fixed); the map on the
//   linear mean instead of the logistic mix 156493. Logistic mixing alone (all learned, no map): 156486;
//   its rates 2^-10 / -11 / -13 / -14: 156657 / 156562 / 156509 / 156567; initial weights (in 1/65536)
//   40000+40000 / 36000+36000 / 28000+28000 / 45000+25000 / 25000+45000: 156526 / 156494 / 156556 / 156583 /
//   156614. The map (all learned, rows by slot kind x fan size, rate 2^-6, mean of mixer and map): 156449, from
//   position 2 only 156480; rates 2^-4 / -5 / -7 / -8 / -9: 156640 / 156517 / 156389 / 156384 / 156393; rows
//   (rate 2^-8): kind only 156445, x spread class 156372, x activity 156329, x fan size x activity 156272, x fan
//   size x the slot's blended context 156311, weights also split by n >= 2 156264; then rate 2^-7 156228; the
//   map's share 1/4 / 3/4 / 1: 156325 / 156164 / 156183 (3/4 at rate 2^-6 156181); without interpolation
//   (nearest knot) 156290; the map indexed by stretch(squash(d)) instead of d +1; a warm-up of the map's rate
//   (2^-(s0 + bit length of its update count), capped at 2^-7; s0 = 1, 2, 3) +51 / +14 / +16; mantissas on the
//   linear mean +80.
// - Angle prediction (rotated frame, one flag per mesh, session 9): each parallelogram is replaced by a mix of it
//   and the apex of the triangle on the gate x-y whose angles at x and y are the angles still missing there
//   (2 pi minus the coded faces' angles, split evenly over the faces not yet coded), scaled together with v's
//   own angle 2 pi / (v's corners) to a sum of pi, in the gate triangle's plane (Vasa & Brunnett 2013 predict
//   the tangential part from the decoded fan's angles and the valences; they also weight by the remaining
//   faces, which lost here, below). The encoder adds a fourth trial (rotated, angle weight 32/32, its own blend
//   fit) and keeps it when smaller. Corpus 162329 -> 156972 B (-3.3 %): bunny00 -7.6 %, elephant-with-holes
//   -1.8 %, the others keep the parallelogram (+0..1 B for the flag). Decode instructions on bunny00 +25.2 %
//   (187.2M -> 234.4M, callgrind), +2.1 % on a mesh without it (cow, 19.37M -> 19.77M); encode +13.7 %
//   (bunny00), +24 % (cow), +28 % (bones: the angle trial's blend fit walks 2048 of its 2154 vertices).
//   A template flag compiling the angle work out of the passes without it: cow decode +5.5 % (the per-vertex
//   callback was no longer inlined). libm's atan2 / sin / cos instead of the polynomials: same bytes, bunny00
//   decode +57 %. Measured and dropped (corpus bytes): without v's angle (x's and y's split angles alone) 158747
//   at weight 24/32 (its best), 158846 at 32/32, 16 and 32 both tried 158847 (16 never won), the trial's blend
//   weights reused from the parallelogram trial instead of refitted 159820; with v's angle, weight 24/32 157209
//   (bones takes it, -24 B, bunny00 +260), the scaling extrapolated 11/8 and 14/8 of the way (weight 24/32)
//   157030 / 157022; angles (without v's) forced on every mesh 179042 (32/32), 173255 (16/32), 169380 (8/32):
//   irregular and CAD triangulations (cheese +33 %, knot1 +34 %, fandisk +46 %, cow +3.3 %, bones +2.2 % at
//   32/32) are better served by the parallelogram; the border vertices' angles predicted from a total of pi
//   instead of skipped: elephant +1.9 %; the split angle mixed with the parallelogram's own angle by the number
//   of faces left at x (weights 1/left, 2/(left+1), 1 / 0.5 / 0.25, 1 when one is left else 0.5): 171899..174630
//   forced on, bunny00 -2.4..-4.3 % only (the even split alone -5.0 %).
//   Also measured this session and dropped (mode forced on): a normal-slot correction from a least-squares
//   quadratic height field over v's coded 1-ring and the parallelograms' z in the rotated frame, fitted height at P
//   (isotropic a + b.s + c|s|^2 from 4 or 6 points, full quadratic from 7; weights 1/2 and 1): 162477..166605
//   (every organic mesh larger: the per-class blend already removes the mean curvature overshoot, and the
//   normal slot is only ~30 % of the geometry's cost on cow and bones, sum log2(1 + |r|) 8.7k normal against
//   21.7k tangential on cow); continuing the gate's bending (the mean slot-0 error of the parallelograms that
//   predict the gate triangle's other two neighbours, weights 1/2 and 1): 164778..167291.
// Residuals go through an Exp-Golomb-style adaptive binarisation (entropy::SIntModel) with warm-up counters.
// - Priors: every model starts from a trained probability and update count (geometry_priors.h, per frame and
//   model; a partner's prior is shared by its fan-size classes), like the context initialisation tables of
//   CABAC (Marpe, Schwarz & Wiegand 2003), instead of p = 1/2, n = 0. bench/train_priors.cpp fits them on 25
//   CGAL meshes outside the dev corpus (the count-weighted mean of the models' final probabilities; the initial
//   count per frame and model family by two-fold cross-validation on the training set). Corpus 163230 ->
//   162682 B (-0.34 %; bones -1.7 %, elephant-with-holes, cow, mushroom -1.0 %), held-out meshes -0.93 % of
//   the geometry. Measured and dropped (dev / held-out geometry): per family for both frames (-0.32 % / -0.90 %);
//   one count for all families (n0 = 1: -0.34 % / -0.81 %;
//   larger counts lose, n0 >= 12 is worse than no prior on the dev corpus); per-model counts from the spread of
//   the training meshes' probabilities (Beta pseudo-count, -0.20 % / -0.72 %); one table for both frames
//   (-0.20 % / -0.74 %); the probabilities after the encoder's frame trial (the first max(512, V/64) vertices)
//   instead of the final ones (per family: -0.29 % / -0.85 %).
#include "tessera/codec/prediction.h"

#include "tessera/codec/geometry_priors.h"
#include "tessera/codec/lifting.h"
#include "tessera/entropy/logistic.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <bit>
#include <system_error>
#include <thread>
#include <cstdlib>

namespace tessera::codec {
namespace {

constexpr std::uint32_t kNone = 0xFFFFFFFFu;
constexpr int kActivity = 8;  // context classes of the neighbours' mean residual bit length
constexpr int kMaxSel = 4;    // parallelogram selection for 2..kMaxSel parallelograms
constexpr int kSpreadNone = 8;  // spread classes 0..7 (2+ parallelograms), 8: fewer than 2
constexpr int kMixLen = 12;     // the decisions of bit lengths below this are mixed (Mix)
constexpr double kSelBias = 1.0;  // the encoder keeps "all" unless a subset saves more than this many bits

// The geometry's binary models (the table-driven update of WarmBitModel: one step entry per update, -1.35 %
// decode instructions against the former shift table + increment).
using Bit = entropy::WarmBitModel;

constexpr int kFrac = kLiftFrac;  // fixed-point bits of the lifting coefficients (lifting.h)
// round(x * 2^kFrac) for |x| <= 1 (truncation of a positive value: no libm call).
inline std::int32_t fixed(double x) {
  return static_cast<std::int32_t>(x * (1 << kFrac) + ((1 << kFrac) + 0.5)) - (1 << kFrac);
}


inline std::uint32_t next_c(std::uint32_t c) { return c % 3 == 2 ? c - 2 : c + 1; }
inline std::uint32_t prev_c(std::uint32_t c) { return c % 3 == 0 ? c + 2 : c - 1; }
inline std::uint32_t mag(std::int64_t x) { return static_cast<std::uint32_t>(std::min<std::int64_t>(x < 0 ? -x : x, 0xFFFFFFFFll)); }
// |x| as unsigned (defined for INT64_MIN too) and a two's-complement wrapping add (no signed overflow).
inline std::uint64_t umag(std::int64_t x) { return x < 0 ? 0u - static_cast<std::uint64_t>(x) : static_cast<std::uint64_t>(x); }
inline void wrap_add(std::int64_t& acc, std::int64_t x) {
  acc = static_cast<std::int64_t>(static_cast<std::uint64_t>(acc) + static_cast<std::uint64_t>(x));
}

constexpr int kSnapNbr = 8;
// Sign context: 4 x the mean vote sv / na (|sv| <= na), rounded half away from zero, + 4: 0..8; 4 when na = 0.
constexpr int sign_class_div(int sv, int na) {
  const int t = 4 * sv;
  return na ? (t >= 0 ? (t + na / 2) / na : -((-t + na / 2) / na)) + 4 : 4;
}
constexpr int kSignTab = 32;  // the same from a table for na <= kSignTab (no division in the common case)
constexpr std::array<std::uint8_t, (kSignTab + 1) * (2 * kSignTab + 1)> kSignClass = [] {
  std::array<std::uint8_t, (kSignTab + 1) * (2 * kSignTab + 1)> t{};
  for (int na = 0; na <= kSignTab; ++na)
    for (int sv = -kSignTab; sv <= kSignTab; ++sv)
      t[static_cast<std::size_t>(na * (2 * kSignTab + 1) + sv + kSignTab)] =
          static_cast<std::uint8_t>((sv < 0 ? -sv : sv) <= na ? sign_class_div(sv, na) : 4);
  return t;
}();
inline int sign_class(int sv, int na) {
  if (na <= kSignTab) return kSignClass[static_cast<std::size_t>(na * (2 * kSignTab + 1) + sv + kSignTab)];
  return sign_class_div(sv, na);
}  // world frame: coded 1-ring neighbours recorded as snap candidates

// A partner's binary model: one estimator with the warm-up of WarmBitModel's fast one (rate 2^-min(bit_length(n+1),
// 5) after n updates). Two estimators here lost (+32 bytes on the corpus) and cost more time.
// The count is kept as min(n, 15) (the rate settles at 2^-5 from n = 15 on): one table entry then gives both the
// shift and the next count.
constexpr std::array<std::uint8_t, 16> kPBitStep = [] {
  std::array<std::uint8_t, 16> t{};
  for (int n = 0; n < 16; ++n) {
    int b = 0;
    for (unsigned x = static_cast<unsigned>(n) + 1u; x; x >>= 1) ++b;
    t[static_cast<std::size_t>(n)] = static_cast<std::uint8_t>((n < 15 ? n + 1 : 15) << 4 | (b < 5 ? b : 5));
  }
  return t;
}();
struct PBit {
  std::uint16_t p = entropy::kProbOne / 2;
  std::uint16_t n = 0;  // min(updates, 15)
  void update(int bit) {
    const unsigned step = kPBitStep[n];
    const unsigned sh = step & 15u;
    n = static_cast<std::uint16_t>(step >> 4);
    const std::uint32_t q = p;
    const std::uint32_t q1 = q - (q >> sh), q0 = q + ((entropy::kProbOne - q) >> sh);
    p = static_cast<std::uint16_t>(bit ? q1 : q0);
  }
};
// The mixing partner of a residual model: the length decisions 0..kMixLen-1 and the two adaptive mantissa bits
// of lengths below kMixLen.
struct PartnerModel {
  PBit prefix[kMixLen];
  PBit mantissa[kMixLen][2];
};
// The learned weights of one slot kind's length decisions kLearnFrom..kMixLen-1 (LMix): per position, the
// model's and the partner's (16 fractional bits, both starting at 1/2). Positions below kLearnFrom, the mantissa
// bits and snap's decisions mix with fixed weights (FMix).
constexpr int kLearnFrom = 2;
constexpr int kApmLen = 8;  // the length decisions below this are refined by a map (Sse)
struct MixWeights {
  std::uint32_t prefix[kMixLen][2];
  MixWeights() {
    for (auto& w : prefix) w[0] = w[1] = 1u << 15;
  }
};

struct Models {
  entropy::SIntModel<25, 2, Bit> r[2][kActivity];  //[0: normal axis, 1: tangential axes][context]
  // The mixing partners of r (Mix below): [slot kind][min(fan size, 7)][spread class, kSpreadNone if n < 2].
  PartnerModel rs[2][8][kSpreadNone + 1];
  Bit all[kMaxSel + 1];
  entropy::SymbolModel<kMaxSel, Bit> subset[kMaxSel + 1];
  Bit sgn[2][9];  // residual sign: [slot kind][4 x the neighbours' mean sign vote, rounded, + 4]
  Bit zero[2][4][kActivity];  // snap: [slot kind][P on a candidate, 2+ candidates][context]: x != P
  Bit hit[2][4][kActivity];  // [slot kind][P on a candidate, 2+ candidates][context]: x equals a candidate
  PBit zero_p[2][4][kSpreadNone + 1];  // their mixing partners: [slot kind][the same][spread class]
  PBit hit_p[2][4][kSpreadNone + 1];
  Bit idx[2][3][4];        // [slot kind][candidates 2, 3, 4+]: its rank by distance to P
  MixWeights mw[2];  // [slot kind]
  // SSE of the mixed length decisions: [slot kind][min(fan size, 7)][the neighbours' activity][position]
  entropy::ApmTable apm[2][5][kActivity][kApmLen];
};

// Priors (docs/format.md §7): every model starts from a trained probability and update count instead of
// p = 1/2, n = 0. The prior slots enumerate the models in a fixed order; a partner's slot is shared by its fan-size
// classes ([slot kind][spread] only). r's own sign model is never used (sgn is) and has no slot.
constexpr int kFamLen = 0, kFamMant = 1, kFamPLen = 2, kFamPMant = 3, kFamSel = 4, kFamSign = 5, kFamSnap = 6,
              kFamPSnap = 7, kFamIdx = 8;
template <class M, class F>
void for_each_prior_slot(M& m, F&& f) {
  std::size_t s = 0;
  for (auto& rk : m.r)
    for (auto& rc : rk) {
      for (auto& b : rc.mag.prefix) f(s++, kFamLen, b);
      for (auto& mk : rc.mag.mantissa)
        for (auto& b : mk) f(s++, kFamMant, b);
    }
  for (int kind = 0; kind < 2; ++kind)
    for (int sp = 0; sp <= kSpreadNone; ++sp) {
      for (int i = 0; i < kMixLen; ++i, ++s)
        for (auto& fan : m.rs[kind]) f(s, kFamPLen, fan[sp].prefix[i]);
      for (int k = 0; k < kMixLen; ++k)
        for (int j = 0; j < 2; ++j, ++s)
          for (auto& fan : m.rs[kind]) f(s, kFamPMant, fan[sp].mantissa[k][j]);
    }
  for (auto& b : m.all) f(s++, kFamSel, b);
  for (auto& sm : m.subset)
    for (auto& b : sm.node) f(s++, kFamSel, b);
  for (auto& sk : m.sgn)
    for (auto& b : sk) f(s++, kFamSign, b);
  for (auto* t : {&m.zero, &m.hit})
    for (auto& a : *t)
      for (auto& c : a)
        for (auto& b : c) f(s++, kFamSnap, b);
  for (auto* t : {&m.zero_p, &m.hit_p})
    for (auto& a : *t)
      for (auto& c : a)
        for (auto& b : c) f(s++, kFamPSnap, b);
  for (auto& a : m.idx)
    for (auto& c : a)
      for (auto& b : c) f(s++, kFamIdx, b);
}
static_assert(kGeometryPriorSlots == 2 * kActivity * 26 * 3 + 2 * (kSpreadNone + 1) * kMixLen * 3 + (kMaxSel + 1) * 17 +
                                         18 + 2 * 2 * 4 * kActivity + 2 * 2 * 4 * (kSpreadNone + 1) + 24);
inline void set_prior(Bit& b, std::uint32_t p, unsigned n) {
  b.fast = b.slow = static_cast<std::uint16_t>(p);
  b.n = static_cast<std::uint16_t>(std::min(n, 127u));
}
inline void set_prior(PBit& b, std::uint32_t p, unsigned n) {
  b.p = static_cast<std::uint16_t>(p);
  b.n = static_cast<std::uint16_t>(std::min(n, 15u));
}
// Sets the models from `p`, `n` (one frame of a prior table).
void apply_priors(Models& m, const std::uint16_t* p, const std::uint8_t* n) {
  for_each_prior_slot(m, [&](std::size_t s, int, auto& b) {
    if (p[s]) set_prior(b, std::clamp<std::uint32_t>(static_cast<std::uint32_t>(p[s]) << 4 | 8u, 256, 65280), n[s]);
  });
}
// Models of one pass in the given frame, from `priors` (nullptr: all at p = 1/2, n = 0). The default priors'
// initial model set of a frame is built once, on first use, and copied (72 KB, 42 KB of it the SSE maps) by
// every later pass (setting the ~7500 models costs ~60k instructions, 0.4 % of a bones decode). (A compile-time image, a constexpr Models
// built by the same code, came out different from the run-time one with GCC 12 and broke the stream; not
// investigated further.)
std::unique_ptr<Models> make_models(const GeometryPriors* priors, bool rotate) {
  auto build = [](const GeometryPriors* pr, bool rot) {
    auto m = std::make_unique<Models>();
    if (pr) apply_priors(*m, pr->p[rot ? 1 : 0], pr->n[rot ? 1 : 0]);
    return m;
  };
  if (priors != &default_geometry_priors()) return build(priors, rotate);
  if (rotate) {
    static const std::unique_ptr<const Models> image = build(priors, true);
    return std::make_unique<Models>(*image);
  }
  static const std::unique_ptr<const Models> image = build(priors, false);
  return std::make_unique<Models>(*image);
}
// Adds a pass's final model states to the tally (the trainer's input).
void add_tally(const Models& m, bool rotate, GeometryModelTally& t) {
  const int fr = rotate ? 1 : 0;
  t.sum_pn[fr].resize(kGeometryPriorSlots), t.sum_n[fr].resize(kGeometryPriorSlots);
  t.sum_ppn[fr].resize(kGeometryPriorSlots);
  for_each_prior_slot(m, [&](std::size_t s, int, const auto& b) {
    double p, n;
    if constexpr (requires { b.fast; }) {
      p = b.p0() / 65536.0, n = b.n;
    } else {
      p = b.p / 65536.0, n = b.n;
    }
    t.sum_pn[fr][s] += p * n;
    t.sum_ppn[fr][s] += p * p * n;
    t.sum_n[fr][s] += n;
  });
}

using Act = std::array<std::uint8_t, 3>;

// Per-axis activity of a vertex: bit length of its residual, capped.
// min(bit_length(|x|), kActivity - 1) | sign code << 3 (16: x > 0, 8: 0, 0: x < 0) of x in [-127, 127]; beyond,
// the length is capped anyway, so the table of the clamped value gives every x's code.
constexpr int kActClamp = 127;
constexpr std::array<std::uint8_t, 2 * kActClamp + 1> kActCode = [] {
  std::array<std::uint8_t, 2 * kActClamp + 1> t{};
  for (int x = -kActClamp; x <= kActClamp; ++x) {
    int b = 0;
    for (unsigned u = static_cast<unsigned>(x < 0 ? -x : x); u; u >>= 1) ++b;
    t[static_cast<std::size_t>(x + kActClamp)] =
        static_cast<std::uint8_t>((b < kActivity - 1 ? b : kActivity - 1) | (x > 0 ? 16 : x < 0 ? 0 : 8));
  }
  return t;
}();
inline Act activity_of(const IVec3& r) {
  Act a;
  for (int k = 0; k < 3; ++k) a[k] = kActCode[static_cast<std::size_t>(std::clamp(r[k], -kActClamp, kActClamp) + kActClamp)];
  return a;
}

// Per-vertex state the predictor reads: the codes and residual activity of coded vertices, and one corner of
// every vertex not yet coded (the start of its fan walk).
class SeparateStore {  // codes in an IVec3 array (given to the encoder, filled by the decoder), own act/corner arrays
 public:
  SeparateStore(IVec3* q, std::size_t n) : q_(q), act_(n, Act{0, 0, 0}), corner_(n, kNone) {}
  std::int32_t code(std::uint32_t v, int k) const { return q_[v][k]; }
  int act(std::uint32_t v, int k) const { return act_[v][k] & 7; }
  int sgn(std::uint32_t v, int k) const { return act_[v][k] >> 3; }
  std::uint32_t corner(std::uint32_t v) const { return corner_[v]; }
  void set_corner(std::uint32_t v, std::uint32_t c) { corner_[v] = c; }
  void set_act(std::uint32_t v, const Act& a) { act_[v] = a; }
  void set(std::uint32_t v, const IVec3& x, const Act& a) {
    q_[v] = x;
    act_[v] = a;
  }

 private:
  IVec3* q_;
  std::vector<Act> act_;
  std::vector<std::uint32_t> corner_;
};

// Decoder store without extra arrays: the output positions themselves, each coordinate's 32 bits holding the code
// (low 24 bits) and its activity (bits 24..26) once the vertex is coded, and the vertex's corner (x) before.
class SlotStore {
 public:
  SlotStore(Vec3f* p, std::size_t n) : p_(p) {
    for (std::size_t v = 0; v < n; ++v) p_[v][0] = std::bit_cast<float>(kNone);
  }
  std::int32_t code(std::uint32_t v, int k) const { return static_cast<std::int32_t>(bits(v, k) & 0xFFFFFFu); }
  int act(std::uint32_t v, int k) const { return static_cast<int>(bits(v, k) >> 24 & 7u); }
  int sgn(std::uint32_t v, int k) const { return static_cast<int>(bits(v, k) >> 27 & 3u); }
  std::uint32_t corner(std::uint32_t v) const { return bits(v, 0); }
  void set_corner(std::uint32_t v, std::uint32_t c) { p_[v][0] = std::bit_cast<float>(c); }
  void set(std::uint32_t v, const IVec3& x, const Act& a) {
    p_[v][0] = std::bit_cast<float>(static_cast<std::uint32_t>(x[0]) | static_cast<std::uint32_t>(a[0]) << 24);
    p_[v][1] = std::bit_cast<float>(static_cast<std::uint32_t>(x[1]) | static_cast<std::uint32_t>(a[1]) << 24);
    p_[v][2] = std::bit_cast<float>(static_cast<std::uint32_t>(x[2]) | static_cast<std::uint32_t>(a[2]) << 24);
  }

 private:
  std::uint32_t bits(std::uint32_t v, int k) const { return std::bit_cast<std::uint32_t>(p_[v][k]); }
  Vec3f* p_;
};

// floor(num / den) for den > 0.
inline std::int64_t floor_div(std::int64_t num, std::int64_t den) {
  return num >= 0 ? num / den : -((-num + den - 1) / den);
}

// What the predictor found for one vertex.
struct Prediction {
  IVec3 pred;                      // mean of all parallelograms (or the fallback)
  std::int64_t ms[3] = {0, 0, 0};  // sum of x + y over the faces with both coded (the edge midpoints, doubled)
  std::int64_t nm = 0;             // their number
  int deg = 0;                     // corners in v's fan (its valence when interior), capped at 255
  std::array<int, 3> ctx;          // per coded slot: neighbours' mean residual bit length
  std::array<int, 3> sctx;         // per coded slot: neighbours' mean residual sign (+1 / 0 / -1), 9 classes
  std::array<int, 3> spread;       // per coded slot: the parallelograms' spread class (0..kSpreadNone)
  std::array<int, 3> axis;         // identity frame: coding order of the axes, normal-most axis first
  bool rot = false;                // residual coded in the rotated frame (normal first)
  bool world_act = true;           // activities stored per world axis (else per coded slot)
  LiftingRotation lift;            // rotated frame: the normal onto slot 0 (lifting.h)
  // The activity to store for slot residuals r.
  Act stored_act(const IVec3& r) const {
    const Act a = activity_of(r);
    if (!world_act) return a;
    Act w{};
    for (int j = 0; j < 3; ++j) w[axis[j]] = a[j];
    return w;
  }
  // World residual d -> coded slots.
  template <class V>
  std::array<std::int64_t, 3> to_slots64(const V& d) const {
    if (!rot) return {d[axis[0]], d[axis[1]], d[axis[2]]};
    return lift.forward(d[0], d[1], d[2]);
  }
  IVec3 to_slots(const IVec3& d) const {
    const auto s = to_slots64(d);
    return {static_cast<std::int32_t>(s[0]), static_cast<std::int32_t>(s[1]), static_cast<std::int32_t>(s[2])};
  }
  // Coded slots -> world residual (exact inverse of to_slots), 64-bit: a corrupt stream may give anything.
  std::array<std::int64_t, 3> from_slots(const IVec3& r) const {
    if (!rot) {
      std::array<std::int64_t, 3> d{};
      for (int j = 0; j < 3; ++j) d[axis[j]] = r[j];
      return d;
    }
    return lift.inverse(r[0], r[1], r[2]);
  }
  bool snap = false;                  // world frame: coordinates may be coded as a neighbour's (Snap)
  std::int32_t nv[3][kSnapNbr];       // per world axis: the codes of the first kSnapNbr coded 1-ring neighbours
  int nn = 0;                         // their number (walk order, each neighbour once)
  std::int64_t par[kMaxSel][3];    // the first kMaxSel parallelograms, in fan order
  int n = 0;                       // number of parallelograms (all of them)
  bool selectable = false;         // 2 <= n <= kMaxSel and the multi-parallelogram mode
  IVec3 subset_mean(unsigned mask, std::int32_t max_code) const {
    std::int64_t s[3] = {0, 0, 0}, c = 0;
    for (int i = 0; i < n && i < kMaxSel; ++i)
      if (mask >> i & 1u) {
        for (int k = 0; k < 3; ++k) s[k] += par[i][k];
        ++c;
      }
    IVec3 r;
    for (int k = 0; k < 3; ++k)
      r[k] = static_cast<std::int32_t>(std::clamp<std::int64_t>(floor_div(2 * s[k] + c, 2 * c), 0, max_code));
    return r;
  }
};

// The snap candidates of one world axis: the distinct values among the coordinates of v's recorded neighbours,
// ranked by distance to the prediction (ties: smaller value first). Computed without stores (bit masks), so the
// fan walk only appends codes.
struct Snap {
  const std::int32_t* c;
  int n;
  unsigned first = 0;  // bit i: c[i] is the first occurrence of its value
  int distinct = 0;
  Snap(const Prediction& p, int a) : c(p.nv[a]), n(p.nn) {
    for (int i = 0; i < n; ++i) {
      bool dup = false;
      for (int j = 0; j < i; ++j) dup |= c[j] == c[i];
      first |= static_cast<unsigned>(!dup) << i;
    }
    distinct = std::popcount(first);
  }
  bool has(std::int32_t x) const {
    bool in = false;
    for (int i = 0; i < n; ++i) in |= c[i] == x;
    return in;
  }
  // Rank of x among the candidates (x must be one).
  int rank(std::int32_t pr, std::int32_t x) const {
    const std::int64_t dx = std::abs(static_cast<std::int64_t>(x) - pr);
    int r = 0;
    for (int i = 0; i < n; ++i) {
      const std::int64_t dc = std::abs(static_cast<std::int64_t>(c[i]) - pr);
      r += (first >> i & 1u) && (dc < dx || (dc == dx && c[i] < x));
    }
    return r;
  }
  std::int32_t value(std::int32_t pr, int rk) const {
    for (int i = 0; i < n; ++i)
      if ((first >> i & 1u) && rank(pr, c[i]) == rk) return c[i];
    return c[0];
  }
  int hit_ctx(std::int32_t pr) const { return 2 * has(pr) + (distinct >= 2); }
};

using SModel = entropy::SIntModel<25, 2, Bit>;
// Mixed decisions: a warm model and its partner (PBit) code one binary decision together in the logistic domain
// (entropy/logistic.h's stretch / squash, integer only, as the connectivity's mixers; Mahoney's lpaq1 2007):
// d = w0 st(p_a) + w1 st(p_b) in 1/256 units clamped to +-2047, p = squash(d) (12 bits); both models are updated
// with the bit. FMix has fixed weights 1/2, 1/2; LMix learns its weights online, w_i += st_i * error >> kMixRate
// (the weights wrap as unsigned adds: no overflow whatever the stream, the same on both sides).
constexpr int kMixRate = 12;
inline std::int32_t sq12(std::int32_t d) { return entropy::kSquash[static_cast<std::size_t>(d + 2047)]; }
// The 16-bit probability of a 12-bit one, in [64, 65472] (at least 1.4e-3 bit per decision, docs/format.md §4).
inline std::uint32_t p16(std::int32_t p12) { return static_cast<std::uint32_t>(std::clamp(p12 * 16 + 8, 64, 65472)); }
inline std::int32_t st_a(const Bit& a) { return entropy::kStretch[a.p0() >> 4]; }
inline std::int32_t st_b(const PBit& b) { return entropy::kStretch[b.p >> 4]; }
// Fixed weights: d = (st_a + st_b) / 2, always within +-2047.
inline std::int32_t fmix_d(const Bit& a, const PBit& b) { return (st_a(a) + st_b(b)) >> 1; }
// Learned weights (xa, xb: the inputs, kept for the update).
inline std::int32_t lmix_d(const Bit& a, const PBit& b, const std::uint32_t* w, std::int32_t& xa, std::int32_t& xb) {
  xa = st_a(a);
  xb = st_b(b);
  const std::int64_t d = (static_cast<std::int64_t>(static_cast<std::int32_t>(w[0])) * xa +
                          static_cast<std::int64_t>(static_cast<std::int32_t>(w[1])) * xb) >> 16;
  return static_cast<std::int32_t>(std::clamp<std::int64_t>(d, -2047, 2047));
}
struct FMix {
  Bit* a;
  PBit* b;
  std::int32_t d = 0, p12 = 2048;
  std::uint32_t p0() {
    d = fmix_d(*a, *b);
    p12 = sq12(d);
    return p16(p12);
  }
  void update(int bit) {
    a->update(bit);
    b->update(bit);
  }
};
struct LMix {
  Bit* a;
  PBit* b;
  std::uint32_t* w;
  std::int32_t xa = 0, xb = 0, d = 0, p12 = 2048;
  std::uint32_t p0() {
    d = lmix_d(*a, *b, w, xa, xb);
    p12 = sq12(d);
    return p16(p12);
  }
  void update(int bit) {
    const std::int32_t err = ((bit ? 0 : 1) << 12) - p12;
    w[0] += static_cast<std::uint32_t>((xa * err) >> kMixRate);
    w[1] += static_cast<std::uint32_t>((xb * err) >> kMixRate);
    a->update(bit);
    b->update(bit);
  }
};
// SSE: a mixed decision refined by an adaptive probability map (lpaq1's APM, entropy::ApmTable): the map's
// estimate a is interpolated between the two knots around the mixer's d, the coded p is
// ((4 - kApmMix) p_mix + kApmMix a) / 4, and the knot nearer to d moves 1/2^kApmRate of the way to the bit.
constexpr int kApmRate = 6;
constexpr int kApmMix = 3;
inline std::uint32_t apm_p(const entropy::ApmTable& t, std::int32_t d, std::int32_t p12, std::int32_t& knot) {
  const std::int32_t pa = t.at(d, knot);
  // Unsigned: both terms are >= 0 (p12 <= 4095, knots <= 65535), so the quotient by 4 is a shift.
  const std::uint32_t p = (static_cast<std::uint32_t>(p12 * 16 + 8) * (4 - kApmMix) + static_cast<std::uint32_t>(pa) * kApmMix) >> 2;
  return std::clamp<std::uint32_t>(p, 64, 65472);
}
template <class M>
struct Sse {
  M mix;
  entropy::ApmTable* apm;
  std::int32_t knot = 0;
  std::uint32_t p0() {
    mix.p0();
    return apm_p(*apm, mix.d, mix.p12, knot);
  }
  void update(int bit) {
    apm->update(knot, bit, kApmRate);
    mix.update(bit);
  }
};
// A residual x: its magnitude with m, the length decisions and the two adaptive mantissa bits of lengths below
// kMixLen mixed with those of m2, the sign with sg. With `nz` (x != 0 known) the first length bit is not coded.
[[gnu::flatten]] inline void encode_res(SModel& m, PartnerModel& m2, MixWeights& mw, entropy::ApmTable* apm, Bit& sg,
                                        std::int32_t x, bool nz, entropy::RangeEncoder& enc_ref) {
  entropy::RangeEncoder enc = enc_ref;
  const std::uint32_t u = mag(x);
  const int k = entropy::bit_length(u);
  for (int i = nz ? 1 : 0; i <= k && i < 25; ++i) {
    if (i < kLearnFrom) {
      Sse<FMix> ms{{&m.mag.prefix[i], &m2.prefix[i]}, &apm[i]};
      enc.encode(ms, i < k);
    } else if (i < kApmLen) {
      Sse<LMix> ms{{&m.mag.prefix[i], &m2.prefix[i], mw.prefix[i]}, &apm[i]};
      enc.encode(ms, i < k);
    } else if (i < kMixLen) {
      LMix mx{&m.mag.prefix[i], &m2.prefix[i], mw.prefix[i]};
      enc.encode(mx, i < k);
    } else {
      enc.encode(m.mag.prefix[i], i < k);
    }
  }
  if (k >= 2) {
    int pos = k - 2;
    for (int j = 0; j < 2 && pos >= 0; ++j, --pos) {
      if (k < kMixLen) {
        FMix mx{&m.mag.mantissa[k][j], &m2.mantissa[k][j]};
        enc.encode(mx, (u >> pos) & 1u);
      } else {
        enc.encode(m.mag.mantissa[k][j], (u >> pos) & 1u);
      }
    }
    if (pos >= 0) enc.encode_direct_wide(u, pos + 1);
  }
  if (u) enc.encode(sg, x < 0);
  enc_ref.take_state(enc);
}
[[gnu::flatten]] inline std::int32_t decode_res(SModel& m, PartnerModel& m2, MixWeights& mw, entropy::ApmTable* apm,
                                                Bit& sg, bool nz, entropy::RangeDecoder& dec) {
  entropy::RangeDecoder d = dec;  // register copy (see UIntModel::decode_local)
  int k = nz ? 1 : 0;
  bool more = true;
  for (; k < kLearnFrom; ++k) {
    Sse<FMix> ms{{&m.mag.prefix[k], &m2.prefix[k]}, &apm[k]};
    if (!d.decode(ms)) {
      more = false;
      break;
    }
  }
  if (more)
    for (; k < kApmLen; ++k) {
      Sse<LMix> ms{{&m.mag.prefix[k], &m2.prefix[k], mw.prefix[k]}, &apm[k]};
      if (!d.decode(ms)) {
        more = false;
        break;
      }
    }
  if (more)
    for (; k < kMixLen; ++k) {
      LMix mx{&m.mag.prefix[k], &m2.prefix[k], mw.prefix[k]};
      if (!d.decode(mx)) {
        more = false;
        break;
      }
    }
  if (more)
    while (k < 25 && d.decode(m.mag.prefix[k])) ++k;
  std::uint32_t u = 0;
  if (k) {
    u = 1;
    int pos = k - 2;
    if (k < kMixLen) {
      for (int j = 0; j < 2 && pos >= 0; ++j, --pos) {
        FMix mx{&m.mag.mantissa[k][j], &m2.mantissa[k][j]};
        u = (u << 1) | static_cast<std::uint32_t>(d.decode(mx));
      }
    } else {
      for (int j = 0; j < 2; ++j, --pos) u = (u << 1) | static_cast<std::uint32_t>(d.decode(m.mag.mantissa[k][j]));
    }
    if (pos >= 0) u = (u << (pos + 1)) | d.decode_direct_wide(pos + 1);
  }
  std::int32_t v = 0;
  if (u) {
    const std::int64_t neg = -static_cast<std::int64_t>(d.decode(sg));
    v = static_cast<std::int32_t>((static_cast<std::int64_t>(u) ^ neg) - neg);
  }
  dec.take_state(d);
  return v;
}

// The mixer's weights and the map row of slot j's residual.
inline MixWeights& mixw(Models& m, int j) { return m.mw[j ? 1 : 0]; }
inline const MixWeights& mixw(const Models& m, int j) { return m.mw[j ? 1 : 0]; }
inline entropy::ApmTable* apm_row(Models& m, const Prediction& p, int j) { return m.apm[j ? 1 : 0][std::clamp(p.deg, 3, 7) - 3][p.ctx[j]]; }
inline const entropy::ApmTable* apm_row(const Models& m, const Prediction& p, int j) {
  return m.apm[j ? 1 : 0][std::clamp(p.deg, 3, 7) - 3][p.ctx[j]];
}
// The mixing partner of models.r[kind][ctx] for slot j.
inline PartnerModel& partner(Models& m, const Prediction& p, int j) { return m.rs[j ? 1 : 0][std::min(p.deg, 7)][p.spread[j]]; }
inline const PartnerModel& partner(const Models& m, const Prediction& p, int j) {
  return m.rs[j ? 1 : 0][std::min(p.deg, 7)][p.spread[j]];
}

// Encoder sampling (not part of the format): the blend weights are fitted on the first max(2048, V/8) vertices
// in coding order, the frame is chosen by coding the first max(512, V/64) each way (corpus: +0.05 % bytes
// against fitting and trying on everything, encode 1.6x faster, with V/4 and V/32; V/8 and V/64 cost another
// +0.04 %, 171558 -> 171627 bytes at 12 bits).
constexpr std::size_t kStatsMin = 2048, kStatsDiv = 8, kTrialMin = 512, kTrialDiv = 64;
// Below this many vertices the trials run on one thread (starting a thread costs more than it saves).
constexpr std::size_t kParallelTrialMin = 256;
// Per-mesh blend of a parallelogram prediction P towards the mean edge midpoint M, in the coded slots:
// slot j's residual is coded minus floor(w/32 * S_j(16 (M - P)) / 16 + 1/2), S = the slot transform, one weight
// for the normal slot and one for the tangential slots per class (sent in the stream).
// The offset is clamped to +-2^21 so that coded values stay below 2^25.
constexpr int kBlendClasses = 8;  // parallelogram count 1 and 2 x fan size <= 5, 6, >= 7; count 3; count 4+
using Blend = std::array<int, 2 * kBlendClasses>;  // [2 * class + (slot > 0)]
inline int blend_class(const Prediction& p) {
  const int d = p.deg <= 5 ? 0 : p.deg == 6 ? 1 : 2;
  return 2 * (p.n <= 2 ? 3 * (p.n - 1) + d : std::min(p.n, 4) + 3);
}
constexpr int kBlendBits = 6;      // each weight is sent as w + 32 in 6 direct bits: w in [-32, 31]
// About 16 (M - P) in slots: trunc(8 ms / nm) - 16 P, the quotient in binary64 (one reciprocal instead of three
// 64-bit divisions; exact agreement of encoder and decoder is all that matters). |M - P| < 2^25 per axis: no
// overflow in the shears.
inline std::array<std::int64_t, 3> blend_dir(const Prediction& p, const IVec3& pr) {
  const double inv = 8.0 / static_cast<double>(p.nm);
  std::int64_t u[3];
  for (int k = 0; k < 3; ++k) u[k] = static_cast<std::int64_t>(static_cast<double>(p.ms[k]) * inv) - 16 * static_cast<std::int64_t>(pr[k]);
  return p.to_slots64(u);
}
inline IVec3 blend_offset(const Prediction& p, const Blend& w, const IVec3& pr) {
  if (p.n == 0 || p.nm == 0) return {0, 0, 0};
  const int c = blend_class(p);
  if (w[c] == 0 && w[c + 1] == 0) return {0, 0, 0};
  const auto u = blend_dir(p, pr);
  IVec3 off;
  for (int j = 0; j < 3; ++j)
    off[j] = static_cast<std::int32_t>(std::clamp<std::int64_t>((w[c + (j > 0)] * u[j] + 256) >> 9, -(1 << 21), 1 << 21));
  return off;
}
// The coded values of vertex value x with unblended prediction pr.
inline IVec3 coded_residual(const Prediction& p, const Blend& w, const IVec3& x, const IVec3& pr) {
  IVec3 d;
  for (int k = 0; k < 3; ++k) d[k] = x[k] - pr[k];
  IVec3 r = p.to_slots(d);
  const IVec3 off = blend_offset(p, w, pr);
  for (int j = 0; j < 3; ++j) r[j] -= off[j];
  return r;
}

// Context of the j-th coded axis: the neighbours' activity blended with the already coded axes' bit lengths.
inline int axis_ctx(const Prediction& p, const IVec3& r, int j) {
  const int a = p.ctx[j];
  if (j == 0) return a;
  int b = 0;
  for (int i = 0; i < j; ++i) b = std::max(b, entropy::bit_length(mag(r[i])));
  return (2 * a + std::min(b, kActivity - 1) + 1) / 3;
}

// Coding order: the uncoded vertex with the most parallelograms available next (bucket queue, FIFO among
// equals); a vertex with a coded neighbour but no parallelogram before an untouched one; seeds in id order.
// Both sides compute it from the connectivity and the coded set alone. Buckets are FIFO queues with lazy
// deletion (a vertex that moves up leaves a stale entry behind, skipped when popped), so the memory is that of
// the front of queued vertices, not O(V), and the order is exactly that of moving the vertex between lists.
class Order {
 public:
  static constexpr int kBuckets = 6;  // 0: touched, no parallelogram; b: min(count, kBuckets - 1) parallelograms
  explicit Order(std::size_t n) : n_(n), state_(n, kUntouched) {}
  bool coded(std::uint32_t v) const { return state_[v] == kCoded; }
  // Next vertex to code (marked coded), or kNone when all are.
  std::uint32_t pop() {
    for (int b = kBuckets - 1; b >= 0; --b) {
      auto& qb = queue_[b];
      while (head_[b] < qb.size()) {
        const std::uint32_t v = qb[head_[b]++];
        if (state_[v] != kCoded && bucket(v) == b) {
          state_[v] = kCoded;
          --live_[b];
          return v;
        }
      }
      qb.clear();
      head_[b] = 0;
    }
    while (seed_ < n_ && state_[seed_] != kUntouched) ++seed_;
    if (seed_ == n_) return kNone;
    state_[seed_] = kCoded;
    return static_cast<std::uint32_t>(seed_++);
  }
  // touch, gain and push inlined into the fan walk (6 gains per vertex; out of line they cost a call each):
  // decode -1.3 % instructions on bunny, -2 % on cheese. The rare compaction of a bucket stays out of line.
  [[gnu::always_inline]] void touch(std::uint32_t u) {
    if (state_[u] == kUntouched) {
      state_[u] = kQueued0;
      push(u, 0);
    }
  }
  // u gains a parallelogram.
  [[gnu::always_inline]] void gain(std::uint32_t u) {
    if (state_[u] == kCoded) return;
    touch(u);
    const int b = bucket(u);
    if (b == kBuckets - 1) return;
    ++state_[u];
    --live_[b];
    push(u, b + 1);
  }

 private:
  // state: untouched, queued with 0..kBuckets-1 parallelograms (capped), coded.
  static constexpr std::uint8_t kUntouched = 0, kQueued0 = 1, kCoded = kQueued0 + kBuckets;
  int bucket(std::uint32_t u) const { return state_[u] - kQueued0; }
  // Appends u to bucket b; drops the stale entries of b (order kept) once they outnumber the live ones.
  [[gnu::always_inline]] void push(std::uint32_t u, int b) {
    auto& qb = queue_[b];
    if (qb.size() > 2 * live_[b] + 1024) [[unlikely]]
      compact(b);
    qb.push_back(u);
    ++live_[b];
  }
  [[gnu::noinline]] void compact(int b) {
    auto& qb = queue_[b];
    std::size_t w = 0;
    for (std::size_t i = head_[b]; i < qb.size(); ++i)
      if (state_[qb[i]] != kCoded && bucket(qb[i]) == b) qb[w++] = qb[i];
    qb.resize(w);
    head_[b] = 0;
  }
  std::size_t n_, seed_ = 0;
  std::vector<std::uint8_t> state_;
  // A bucket's entries: a vector used as storage (its size is the capacity) and the used length, so that the
  // inlined push is a compare and a store; growth (doubling) stays out of line.
  struct Fifo {
    std::vector<std::uint32_t> buf;
    std::size_t len = 0;
    std::size_t size() const { return len; }
    std::uint32_t& operator[](std::size_t i) { return buf[i]; }
    void clear() { len = 0; }
    void resize(std::size_t n) { len = n; }  // shrinking only
    [[gnu::always_inline]] void push_back(std::uint32_t u) {
      if (len == buf.size()) [[unlikely]]
        grow();
      buf[len++] = u;
    }
    [[gnu::noinline]] void grow() { buf.resize(std::max<std::size_t>(64, 2 * buf.size())); }
  };
  std::array<Fifo, kBuckets> queue_;
  std::array<std::size_t, kBuckets> head_{}, live_{};
};

// The state of one pass of run() between calls, so that an encoder trial over a prefix can be resumed.
struct RunState {
  explicit RunState(std::size_t n) : order(n) {}
  Order order;
  std::uint64_t budget = 0;
  std::uint32_t last = kNone;
  std::size_t step = 0;
  bool started = false;
  Prediction p;
  // Angle prediction (AnglePredict): its weight in 1/32 (0: off); per vertex the corner count (0 on a border),
  // and the angle sum (fixed point, kAngleOne per radian, saturating) and number of its faces whose three
  // vertices are coded: 6 bytes per vertex, which keeps the decoder's peak under 2x the indexed mesh.
  int angle = 0;
  std::vector<std::uint8_t> adeg, acnt;
  std::vector<std::uint32_t> asum;
};

// The angle-based tangential prediction (Vasa & Brunnett 2013, who predict the angles of v's triangle at the gate
// from the angles already decoded around the gate's vertices): the angle of v's triangle at x is the angle still
// missing at x (2 pi minus its coded faces' angles) split evenly over x's faces not yet coded, likewise at y;
// v is then placed in the gate triangle's plane, on the side away from z, at the apex of the triangle on x-y
// with these two angles, and mixed with the parallelogram x + y - z with weight `angle`/32. Border gates (x or y
// on a border) keep the parallelogram. Doubles with + - * / and sqrt only (correctly rounded in IEEE binary64)
// and polynomial arctangent / sine / cosine (about 1e-5 rad; libm's atan2, sin and cos cost +30 % decode
// instructions on bunny00 and may differ between libraries): encoder and decoder evaluate the same expressions
// in the same order.
constexpr double kPi = 3.14159265358979323846;
constexpr double kAngleOne = 268435456.0;  // 2^28 per radian: sums up to 16 rad in a u32, steps of 4e-9 rad
// Adds angle t in [0, pi] to a fixed-point sum (saturating; rounding half up is exact in doubles).
inline void add_angle(std::uint32_t& sum, double t) {
  const std::uint64_t s = sum + static_cast<std::uint64_t>(t * kAngleOne + 0.5);
  sum = s > 0xFFFFFFFFull ? 0xFFFFFFFFu : static_cast<std::uint32_t>(s);
}
// atan(a) for a in [0, 1] (Abramowitz & Stegun 4.4.47, |error| <= 1e-5).
inline double atan01(double a) {
  const double a2 = a * a;
  return a * (0.9998660 + a2 * (-0.3302995 + a2 * (0.1801410 + a2 * (-0.0851330 + a2 * 0.0208351))));
}
// The angle between two vectors with cross-product length yy >= 0 and dot product xx, in [0, pi].
inline double vec_angle(double yy, double xx) {
  const double ax = xx < 0 ? -xx : xx;
  if (yy == 0 && ax == 0) return 0;
  double r = yy <= ax ? atan01(yy / ax) : kPi / 2 - atan01(ax / yy);
  return xx < 0 ? kPi - r : r;
}
// sin and cos of t in [0, pi] (Taylor series to degree 10/11 on [0, pi/2], |error| < 1e-7).
inline void sin_cos(double t, double& sn, double& cs) {
  const bool hi = t > kPi / 2;
  const double u = hi ? kPi - t : t, u2 = u * u;
  sn = u * (1 + u2 * (-1.0 / 6 + u2 * (1.0 / 120 + u2 * (-1.0 / 5040 + u2 * (1.0 / 362880 - u2 / 39916800)))));
  const double c = 1 + u2 * (-0.5 + u2 * (1.0 / 24 + u2 * (-1.0 / 720 + u2 * (1.0 / 40320 - u2 / 3628800))));
  cs = hi ? -c : c;
}
template <class QF>
[[gnu::noinline]] void angle_predict(const RunState& rs, std::uint32_t v, std::uint32_t x, std::uint32_t y, std::uint32_t z, QF&& Q, std::int64_t* t) {
  const int lx = static_cast<int>(rs.adeg[x]) - static_cast<int>(rs.acnt[x]);
  const int ly = static_cast<int>(rs.adeg[y]) - static_cast<int>(rs.acnt[y]);
  if (lx <= 0 || ly <= 0) return;  // also x or y on a border (corner count 0)
  double al = (2 * kPi - rs.asum[x] / kAngleOne) / lx, be = (2 * kPi - rs.asum[y] / kAngleOne) / ly;
  if (rs.adeg[v] >= 3) {  // v not on a border: with v's angle 2 pi / (v's corners), scaled to a sum of pi
    const double sc = kPi / (al + be + 2 * kPi / rs.adeg[v]);
    al *= sc, be *= sc;
  }
  if (!(al > 0.05 && be > 0.05 && al + be < kPi - 0.05)) return;
  double e[3], g[3];
  for (int k = 0; k < 3; ++k) e[k] = Q(y, k) - Q(x, k), g[k] = Q(z, k) - Q(x, k);
  const double l2 = e[0] * e[0] + e[1] * e[1] + e[2] * e[2];
  if (l2 <= 0) return;
  const double ge = (g[0] * e[0] + g[1] * e[1] + g[2] * e[2]) / l2;
  double f[3];
  for (int k = 0; k < 3; ++k) f[k] = ge * e[k] - g[k];  // in the gate's plane, perpendicular to e, away from z
  const double fl2 = f[0] * f[0] + f[1] * f[1] + f[2] * f[2];
  if (fl2 <= 0) return;
  // Apex: the foot at cot(al) / (cot(al) + cot(be)) of x-y, the height |xy| / (cot(al) + cot(be)).
  double sa, ca, sb, cb;
  sin_cos(al, sa, ca);
  sin_cos(be, sb, cb);
  const double den = ca * sb + cb * sa;  // sin(al + be) > 0: cot(al) + cot(be) = den / (sa sb)
  if (!(den > 1e-3)) return;
  const double fe = ca * sb / den, fh = sa * sb / den * std::sqrt(l2 / fl2);
  const double w = rs.angle / 32.0;
  std::int64_t r[3];
  for (int k = 0; k < 3; ++k) {
    const double a = w * (Q(x, k) + fe * e[k] + fh * f[k]) + (1 - w) * static_cast<double>(t[k]);
    if (!(a > -33554432.0 && a < 67108864.0)) return;  // far off the grid (a degenerate gate): the parallelogram
    r[k] = static_cast<std::int64_t>(a + 33554432.5) - 33554432;  // round half up, truncation of a positive value
  }
  for (int k = 0; k < 3; ++k) t[k] = r[k];
}
// Adds the angles of the triangle (a, b, c) to the sums of its vertices: one cross product (twice the area, the
// same at every corner), two angles, the third pi minus them.
template <class QF>
[[gnu::noinline]] void add_angles(RunState& rs, std::uint32_t a, std::uint32_t b, std::uint32_t c, QF&& Q) {
  double e1[3], e2[3], e3[3];
  for (int k = 0; k < 3; ++k) e1[k] = Q(b, k) - Q(a, k), e2[k] = Q(c, k) - Q(a, k), e3[k] = Q(c, k) - Q(b, k);
  const double cx = e1[1] * e2[2] - e1[2] * e2[1], cy = e1[2] * e2[0] - e1[0] * e2[2], cz = e1[0] * e2[1] - e1[1] * e2[0];
  const double yy = std::sqrt(cx * cx + cy * cy + cz * cz);
  const double ta = vec_angle(yy, e1[0] * e2[0] + e1[1] * e2[1] + e1[2] * e2[2]);
  const double tb = vec_angle(yy, -(e1[0] * e3[0] + e1[1] * e3[1] + e1[2] * e3[2]));
  add_angle(rs.asum[a], ta);
  add_angle(rs.asum[b], tb);
  add_angle(rs.asum[c], std::max(0.0, kPi - ta - tb));
  for (const std::uint32_t u : {a, b, c})
    if (rs.acnt[u] < 255) ++rs.acnt[u];
}

// Runs the prediction over all n vertices in coding order (from rs.step, up to `limit` steps in all);
// `code(v, prediction)` encodes or decodes vertex v's residual and must leave q[v] and act[v] set. Returns false
// on inconsistent corner data. Calling it again with the same state, store and a larger limit goes on exactly
// where it stopped.
template <class Code, class Store>
bool run(std::span<const VertexId> corners, std::uint64_t manifold_faces, std::span<const std::uint32_t> opp, std::size_t n,
         std::int32_t max_code, bool single, bool rotate, std::size_t limit, Store& st, Code&& code, RunState& rs) {
  auto Q = [&st](std::uint32_t v, int k) -> std::int32_t { return st.code(v, k); };
  const VertexId* V = corners.data();
  const std::uint32_t nc = static_cast<std::uint32_t>(3 * manifold_faces);
  if (!rs.started) {
    for (std::uint32_t c = 0; c < nc; ++c) st.set_corner(V[c].value, c);
    rs.budget = 2ull * nc + 16;
    rs.started = true;
    if (rs.angle) {
      rs.adeg.assign(n, 0), rs.acnt.assign(n, 0), rs.asum.assign(n, 0);
      for (std::uint32_t c = 0; c < nc; ++c) {
        const std::uint32_t u = V[c].value;
        if (u >= n) return false;
        if (rs.adeg[u] < 255) ++rs.adeg[u];
        if (opp[c] == kNone) rs.acnt[V[next_c(c)].value % n] = rs.acnt[V[prev_c(c)].value % n] = 1;  // border
      }
      for (std::size_t u = 0; u < n; ++u)
        if (rs.acnt[u]) rs.adeg[u] = 0, rs.acnt[u] = 0;
    }
  }
  // A local copy of the corner budget (stored back on the way out): through the reference it would be reloaded
  // and stored at every corner (the order's char-sized state stores may alias it).
  std::uint64_t budget = rs.budget;
  struct Keep {
    std::uint64_t& dst;
    const std::uint64_t& src;
    ~Keep() { dst = src; }
  } keep{rs.budget, budget};
  Order& order = rs.order;
  std::uint32_t& last = rs.last;
  // Walks v's fan (one umbrella through the opposite table), calling f(c) for every corner c at v: backwards
  // (prev) from v's recorded corner, then, when that reaches a border, forwards (next) from it. One call site of
  // f, so that the compiler inlines the visitor into the walk (two call sites kept it an out-of-line call per
  // corner: decode -6.5 % instructions on bunny).
  auto fan = [&](std::uint32_t v, auto&& f) -> bool {
    const std::uint32_t s = st.corner(v);
    if (s == kNone) return true;
    std::uint32_t c = s;
    bool forward = false;
    for (;;) {
      if (V[c].value != v || budget-- == 0) return false;
      f(c);
      if (!forward) {
        const std::uint32_t o = opp[prev_c(c)];
        if (o != kNone) {
          c = prev_c(o);
          if (c == s) return true;
          continue;
        }
        forward = true;
        c = s;
      }
      const std::uint32_t o = opp[next_c(c)];
      if (o == kNone) return true;
      c = next_c(o);
      if (c == s) return false;
    }
  };
  Prediction& p = rs.p;
  const bool angle_on = rs.angle != 0;
  for (std::size_t& step = rs.step; step < n && step < limit; ++step) {
    const std::uint32_t v = order.pop();
    if (v == kNone) return false;  // cannot happen: n pops for n vertices
    auto known = [&](std::uint32_t x) { return x != v && order.coded(x); };
    std::int64_t ps[3] = {0, 0, 0}, ms[3] = {0, 0, 0}, p1[3] = {0, 0, 0}, nrm[3] = {0, 0, 0};
    std::uint32_t first_corner = kNone;  // smallest corner giving a parallelogram: v's creation triangle
    std::uint32_t np = 0, nm = 0, nb = kNone, nact = 0;
    std::uint32_t actsum[3] = {0, 0, 0};
    int sgnsum[3] = {0, 0, 0};
    // One walk of v's fan both predicts v and updates the order: the new parallelograms depend only on which
    // vertices are coded (v now is), so they can be counted before v's residual is coded.
    std::uint32_t deg = 0;  // corners in v's fan
    constexpr int kMaxFaces = 32;  // faces (v, x, y) completed by v whose angles enter the sums (the first 32)
    std::uint32_t fx[kMaxFaces], fy[kMaxFaces];
    int nfaces = 0;
    p.snap = !rotate;
    p.nn = 0;
    auto visit = [&](std::uint32_t c) {
      ++deg;
      const std::uint32_t cx = next_c(c), cy = prev_c(c);
      const std::uint32_t x = V[cx].value, y = V[cy].value;
      const bool kx = known(x), ky = known(y);
      if (!kx) order.touch(x);
      if (!ky) order.touch(y);
      if (kx && ky) {
        // z across (x, y): known before its gain as after it (gain never codes a vertex, and skips coded ones).
        const std::uint32_t oc = opp[c];
        const std::uint32_t z = oc != kNone ? V[oc].value : kNone;
        const bool kz = oc != kNone && known(z);
        if (oc != kNone && !kz) order.gain(z);                 // across (x, y): x + y - v
        if (opp[cy] != kNone) order.gain(V[opp[cy]].value);  // across (v, x): v + x - y
        if (opp[cx] != kNone) order.gain(V[opp[cx]].value);  // across (y, v): v + y - x
        if (kz) {
          std::int64_t t[3], a[3], b[3];
          for (int k = 0; k < 3; ++k) {
            t[k] = static_cast<std::int64_t>(Q(x, k)) + Q(y, k) - Q(z, k);
            a[k] = Q(z, k) - Q(x, k);
            b[k] = Q(z, k) - Q(y, k);
          }
          if (angle_on) angle_predict(rs, v, x, y, z, Q, t);
          for (int k = 0; k < 3; ++k) ps[k] += t[k];
          // Normal of the neighbour triangle (y, x, z), oriented like v's face (v, x, y).
          // Wrapping sums: each term is < 2^50, but a huge fan of a corrupt or adversarial stream could overflow
          // a signed sum (undefined behaviour); wrapped, the normal is merely a poor one, the same on both sides.
          wrap_add(nrm[0], b[1] * a[2] - b[2] * a[1]);
          wrap_add(nrm[1], b[2] * a[0] - b[0] * a[2]);
          wrap_add(nrm[2], b[0] * a[1] - b[1] * a[0]);
          if (np < kMaxSel)
            for (int k = 0; k < 3; ++k) p.par[np][k] = t[k];
          if (c < first_corner) {
            first_corner = c;
            for (int k = 0; k < 3; ++k) p1[k] = t[k];
          }
          ++np;
        }
        for (int k = 0; k < 3; ++k) ms[k] += static_cast<std::int64_t>(Q(x, k)) + Q(y, k);
        if (angle_on && nfaces < kMaxFaces) fx[nfaces] = x, fy[nfaces] = y, ++nfaces;
        ++nm;
        for (int k = 0; k < 3; ++k) actsum[k] += st.act(x, k) + st.act(y, k);
        for (int k = 0; k < 3; ++k) sgnsum[k] += st.sgn(x, k) + st.sgn(y, k);
        nact += 2;
      } else if (kx) {
        nb = x;
      } else if (ky) {
        nb = y;
      }
      // Snap candidates: every coded neighbour once, as the x of its corner, or as the y where the fan ends.
      if (!rotate && p.nn < kSnapNbr) {
        if (kx) {
          for (int k = 0; k < 3; ++k) p.nv[k][p.nn] = Q(x, k);
          ++p.nn;
        }
        if (ky && opp[cx] == kNone && p.nn < kSnapNbr) {
          for (int k = 0; k < 3; ++k) p.nv[k][p.nn] = Q(y, k);
          ++p.nn;
        }
      }
    };
    if (!fan(v, visit)) return false;
    IVec3& pred = p.pred;
    if (np && single) {
      for (int k = 0; k < 3; ++k) pred[k] = static_cast<std::int32_t>(std::clamp<std::int64_t>(p1[k], 0, max_code));
    } else if (np) {
      for (int k = 0; k < 3; ++k)
        pred[k] = static_cast<std::int32_t>(std::clamp<std::int64_t>(floor_div(2 * ps[k] + np, 2 * np), 0, max_code));
    } else if (nm) {
      for (int k = 0; k < 3; ++k)
        pred[k] = static_cast<std::int32_t>(std::clamp<std::int64_t>(floor_div(ms[k] + nm, 2 * nm), 0, max_code));
    } else if (nb != kNone) {
      for (int k = 0; k < 3; ++k) pred[k] = Q(nb, k);
      for (int k = 0; k < 3; ++k) actsum[k] = st.act(nb, k);
      nact = 1;
    } else if (last != kNone) {
      for (int k = 0; k < 3; ++k) pred[k] = Q(last, k);
      for (int k = 0; k < 3; ++k) actsum[k] = st.act(last, k);
      nact = 1;
    } else {
      pred = {max_code / 2, max_code / 2, max_code / 2};
    }
    std::array<int, 3> ctx;
    for (int k = 0; k < 3; ++k)
      ctx[k] = nact ? std::min(kActivity - 1, static_cast<int>((actsum[k] + nact / 2) / nact)) : kActivity - 1;
    const std::uint64_t a0 = umag(nrm[0]), a1 = umag(nrm[1]), a2 = umag(nrm[2]);
    const int dom = (a0 >= a1 && a0 >= a2) ? 0 : (a1 >= a2 ? 1 : 2);
    p.axis = {dom, (dom + 1) % 3, (dom + 2) % 3};
    for (int j = 0; j < 3; ++j) {
      // Sign codes are sign + 1, so the vote sum is the code sum minus the neighbours used (2 per face).
      const int na = static_cast<int>(2 * nm);
      p.sctx[j] = sign_class(sgnsum[rotate ? j : p.axis[j]] - na, na);
    }
    // Activities are stored per world axis without rotation, per coded slot with it.
    p.world_act = !rotate;
    for (int j = 0; j < 3; ++j) p.ctx[j] = rotate ? ctx[j] : ctx[p.axis[j]];
    p.rot = false;
    if (rotate && (nrm[0] | nrm[1] | nrm[2]) != 0) {
      // Frame: rotate N onto +x by two plane rotations, (x, y) then (x, z), each |angle| <= 90 degrees (after
      // an exact half turn in (x, y) when N_x < 0), each done as three integer lifting shears (exactly invertible).
      p.rot = true;
      double a = static_cast<double>(nrm[0]), b = static_cast<double>(nrm[1]);
      const double c = static_cast<double>(nrm[2]);
      p.lift.flip = a < 0;
      if (p.lift.flip) a = -a, b = -b;
      // t1 = b / (rho + a), s1 = b / rho, t2 = c / (len + rho), s2 = c / len with a single division.
      const double rho = std::sqrt(a * a + b * b), len = std::sqrt(rho * rho + c * c);
      const double d1 = rho * (rho + a), d2 = len * (len + rho);
      if (rho > 0) {
        const double inv = 1.0 / (d1 * d2);
        const double b2 = b * d2, c1 = c * d1;
        p.lift.t1 = fixed(b2 * rho * inv);
        p.lift.s1 = fixed(b2 * (rho + a) * inv);
        p.lift.t2 = fixed(c1 * len * inv);
        p.lift.s2 = fixed(c1 * (len + rho) * inv);
      } else {  // N along z: a quarter turn in (x, z)
        p.lift.t1 = p.lift.s1 = 0;
        p.lift.t2 = p.lift.s2 = c > 0 ? (1 << kFrac) : -(1 << kFrac);
      }
    }
    p.n = static_cast<int>(std::min<std::uint32_t>(np, 255));
    p.nm = nm;
    p.deg = static_cast<int>(std::min<std::uint32_t>(deg, 255));
    for (int k = 0; k < 3; ++k) p.ms[k] = ms[k];
    p.selectable = !single && np >= 2 && np <= static_cast<std::uint32_t>(kMaxSel);
    p.spread = {kSpreadNone, kSpreadNone, kSpreadNone};
    if (np >= 2) {
      // Spread of the first m = min(n, 4) parallelograms in the coded slots: S_j = the sum over i = 1..m-1 of
      // |slot j of (par_i - par_0)|, its class the bit length of S_j * R_m >> 16 (R_m ~ 2^16 / m, no division)
      // minus 1, in 0..7. (Deviations from P instead: 14 bytes smaller, one more rotation per vertex.)
      static constexpr std::int64_t kRecip[kMaxSel + 1] = {0, 65536, 32768, 21845, 16384};
      const int m = static_cast<int>(std::min<std::uint32_t>(np, kMaxSel));
      std::int64_t sa[3] = {0, 0, 0};
      for (int i = 1; i < m; ++i) {
        std::int64_t d[3];
        for (int k = 0; k < 3; ++k) d[k] = p.par[i][k] - p.par[0][k];
        const auto sl = p.to_slots64(d);
        for (int j = 0; j < 3; ++j) sa[j] += static_cast<std::int64_t>(umag(sl[j]));
      }
      for (int j = 0; j < 3; ++j)
        p.spread[j] = std::clamp(entropy::bit_length(static_cast<std::uint32_t>(std::min<std::int64_t>(sa[j] * kRecip[m] >> 16, 1 << 24))) - 1, 0, kSpreadNone - 1);
    }
    if (!code(v, p)) return false;
    for (int i = 0; i < nfaces; ++i) add_angles(rs, v, fx[i], fy[i], Q);
    last = v;
  }
  return true;
}
template <class Code, class Store>
bool run(std::span<const VertexId> corners, std::uint64_t manifold_faces, std::span<const std::uint32_t> opp,
         std::size_t n, std::int32_t max_code, bool single, bool rotate, std::size_t limit, Store& st, Code&& code) {
  RunState rs(n);
  return run(corners, manifold_faces, opp, n, max_code, single, rotate, limit, st, std::forward<Code>(code), rs);
}

// Cost in bits of coding bit `b` with probability-of-zero p0 (table of -log2 over 4096 steps).
inline double p_cost(std::uint32_t p0, int b) {
  static const std::array<float, 4096> table = [] {
    std::array<float, 4096> t{};
    for (int i = 0; i < 4096; ++i) t[i] = static_cast<float>(-std::log2((i + 0.5) / 4096.0));
    return t;
  }();
  const std::uint32_t p = b ? entropy::kProbOne - p0 : p0;
  return table[std::min<std::uint32_t>(p >> 4, 4095)];
}
// The same with model m in its current state.
inline double bit_cost(const Bit& m, int b) {
  return p_cost(m.p0(), b);
}
// The costs of the mixed decisions (FMix; Sse of FMix or LMix given the mixer's d) in the current states.
inline double fmix_cost(const Bit& a, const PBit& m2, int b) { return p_cost(p16(sq12(fmix_d(a, m2))), b); }
inline double sse_cost(const entropy::ApmTable& t, std::int32_t d, int b) {
  std::int32_t knot;
  return p_cost(apm_p(t, d, sq12(d), knot), b);
}
// The cost of encode_res(m, m2, mw, apm, sg, x, nz) with the current model states.
inline double res_cost(const SModel& m, const PartnerModel& m2, const MixWeights& mw, const entropy::ApmTable* apm,
                       const Bit& sg, std::int32_t x, bool nz) {
  double bits = 0;
  const std::uint32_t u = mag(x);
  const int k = entropy::bit_length(u);
  for (int i = nz ? 1 : 0; i <= k && i < 25; ++i) {
    if (i < kLearnFrom) {
      bits += sse_cost(apm[i], fmix_d(m.mag.prefix[i], m2.prefix[i]), i < k);
    } else if (i < kMixLen) {
      std::int32_t xa, xb;
      const std::int32_t d = lmix_d(m.mag.prefix[i], m2.prefix[i], mw.prefix[i], xa, xb);
      bits += i < kApmLen ? sse_cost(apm[i], d, i < k) : p_cost(p16(sq12(d)), i < k);
    } else {
      bits += bit_cost(m.mag.prefix[i], i < k);
    }
  }
  if (k >= 2) {
    int pos = k - 2;
    for (int i = 0; i < 2 && pos >= 0; ++i, --pos) {
      const int b = (u >> pos) & 1u;
      bits += k < kMixLen ? fmix_cost(m.mag.mantissa[k][i], m2.mantissa[k][i], b) : bit_cost(m.mag.mantissa[k][i], b);
    }
    bits += pos + 1;
  }
  if (u) bits += bit_cost(sg, x < 0);
  return bits;
}


// Cost of coding residual vector r (coded slots) with the current model states. Stops early (returning a value
// >= bound) once the partial sum reaches `bound`: every term is >= 0, so the caller's comparison is unchanged.
inline double model_cost(const Models& models, const Prediction& p, const IVec3& r, const IVec3& pred,
                         double bound = std::numeric_limits<double>::infinity()) {
  double bits = 0;
  IVec3 rc = r;
  for (int j = 0; j < 3; ++j) {
    if (bits >= bound) return bits;
    const int ctx = axis_ctx(p, rc, j);
    if (p.snap) {
      const int a = p.axis[j];
      if (p.nn) {
        const Snap sn(p, a);
        const bool on = sn.has(pred[a]);
        const int d2 = sn.distinct - on;
        bits += fmix_cost(models.zero[j ? 1 : 0][2 * on + (sn.distinct >= 2)][ctx], models.zero_p[j ? 1 : 0][2 * on + (sn.distinct >= 2)][p.spread[j]], r[j] != 0);
        if (r[j] == 0) continue;
        const std::int32_t xa = pred[a] + r[j];
        if (d2 > 0) {
          const bool hit = sn.has(xa);
          bits += fmix_cost(models.hit[j ? 1 : 0][2 * on + (d2 >= 2)][ctx], models.hit_p[j ? 1 : 0][2 * on + (d2 >= 2)][p.spread[j]], hit);
          if (hit) {
            const int rk = sn.rank(pred[a], xa) - on;
            const Bit* sm = models.idx[j ? 1 : 0][std::max(0, std::min(d2, 4) - 2)];
            for (int i = 0; i + 1 < d2; ++i) {
              bits += bit_cost(sm[std::min(i, 3)], rk > i);
              if (rk == i) break;
            }
            rc[j] = 0;
            continue;
          }
        }
        bits += res_cost(models.r[j ? 1 : 0][ctx], partner(models, p, j), mixw(models, j), apm_row(models, p, j), models.sgn[j ? 1 : 0][p.sctx[j]], r[j], true);
        continue;
      }
    }
    bits += res_cost(models.r[j ? 1 : 0][ctx], partner(models, p, j), mixw(models, j), apm_row(models, p, j), models.sgn[j ? 1 : 0][p.sctx[j]], r[j], false);
  }
  return bits;
}

// log2(2^n - 2): the cost of naming one of the proper subsets of n parallelograms.
inline double log2_subsets(int n) {
  static const std::array<double, kMaxSel + 1> t = [] {
    std::array<double, kMaxSel + 1> a{};
    for (int i = 2; i <= kMaxSel; ++i) a[i] = std::log2(static_cast<double>((1u << i) - 2u));
    return a;
  }();
  return t[n];
}

// The blend fit's samples: (r, u) per class and slot kind, r = the slot residual of P = the mean of all
// parallelograms, u = the slots of M - P. Only the geometry of the rotated frame's prediction enters (not the
// activities, the models or the weights), so a rotated trial's walk can record them for its vertices.
struct FitPairs {
  std::vector<std::pair<float, float>> pairs[2 * kBlendClasses];
  void add(const Prediction& p, const IVec3& x) {
    if (p.n == 0 || p.nm == 0) return;
    const int c = blend_class(p);
    IVec3 d;
    for (int k = 0; k < 3; ++k) d[k] = x[k] - p.pred[k];
    const IVec3 r = p.to_slots(d);
    const auto u = blend_dir(p, p.pred);
    for (int j = 0; j < 3; ++j)
      if (u[j] != 0) pairs[c + (j > 0)].emplace_back(static_cast<float>(r[j]), static_cast<float>(u[j]) / 16.0f);
  }
};

// One encoder pass's state (models, store, traversal), kept between encode_mode calls to resume a trial.
struct ModeState {
  ModeState(std::span<const IVec3> q, const GeometryPriors* priors, bool rotate, int angle = 0)
      : models(make_models(priors, rotate)), st(const_cast<IVec3*>(q.data()), q.size()), rs(q.size()) {
    rs.angle = angle;
  }
  std::unique_ptr<Models> models;
  SeparateStore st;  // the store never writes codes on the encoder side (set_act only)
  RunState rs;
  bool header = false;
};

// Encodes the stream header, then the vertices in coding order up to step `limit`; with the same `ms` and
// encoder, a later call with a larger limit continues the same stream.
void encode_mode(const Mesh& mesh, std::uint64_t manifold_faces, std::span<const std::uint32_t> opposite,
                 std::span<const IVec3> q, std::int32_t max_code, bool single, bool rotate, const Blend& w,
                 entropy::RangeEncoder& enc, std::size_t limit, ModeState& ms, FitPairs* fit = nullptr) {
  auto& models = ms.models;
  SeparateStore& st = ms.st;
  if (!ms.header) {
    ms.header = true;
    enc.encode_direct(single ? 1u : 0u, 1);
    enc.encode_direct(rotate ? 1u : 0u, 1);
    // The weights only with the rotated frame, after a flag (the world frame never blends).
    const bool any = rotate && std::any_of(w.begin(), w.end(), [](int x) { return x != 0; });
    if (rotate) enc.encode_direct(any ? 1u : 0u, 1);
    if (any)
      for (int c = 0; c < 2 * kBlendClasses; ++c)
        enc.encode_direct(static_cast<std::uint32_t>(w[c] + 32), kBlendBits);
    // The angle prediction's weight (rotated frame only): a flag, then angle / 8 - 1 in 2 bits.
    if (rotate) enc.encode_direct(ms.rs.angle ? 1u : 0u, 1);
    if (rotate && ms.rs.angle) enc.encode_direct(static_cast<std::uint32_t>(ms.rs.angle / 8 - 1), 2);
  }
  run(mesh.indices(), manifold_faces, opposite, q.size(), max_code, single, rotate, limit, st,
      [&](std::uint32_t v, const Prediction& p) {
        if (fit) fit->add(p, q[v]);
        IVec3 pred = p.pred;
        if (p.selectable) {
          // Rate estimate: residual cost with the current model states + the cost of signalling the choice.
          const unsigned full = (1u << p.n) - 1u;
          double best_cost = model_cost(*models, p, coded_residual(p, w, q[v], pred), pred) + bit_cost(models->all[p.n], 0);
          const double other = bit_cost(models->all[p.n], 1) + log2_subsets(p.n) + kSelBias;
          unsigned best = full;
          // A subset pays `other` before its residual: none can win when that alone reaches the full set's cost
          // (exact pruning, the choice is unchanged).
          for (unsigned m = 1; m < full && other < best_cost; ++m) {
            const IVec3 pm = p.subset_mean(m, max_code);
            const double c = model_cost(*models, p, coded_residual(p, w, q[v], pm), pm, best_cost - other + 1e-6) + other;
            if (c < best_cost) best_cost = c, best = m;
          }
          enc.encode(models->all[p.n], best != full);
          if (best != full) {
            models->subset[p.n].encode(enc, best);
            pred = p.subset_mean(best, max_code);
          }
        }
        const IVec3 r = coded_residual(p, w, q[v], pred);
        IVec3 rc = r;
        for (int j = 0; j < 3; ++j) {
          const int ctx = axis_ctx(p, rc, j);
          if (p.snap) {
            const int a = p.axis[j];
            if (p.nn) {
              const Snap sn(p, a);
              const bool on = sn.has(pred[a]);
              const int d2 = sn.distinct - on;
              FMix mz{&models->zero[j ? 1 : 0][2 * on + (sn.distinct >= 2)][ctx], &models->zero_p[j ? 1 : 0][2 * on + (sn.distinct >= 2)][p.spread[j]]};
              enc.encode(mz, r[j] != 0);
              if (r[j] == 0) continue;
              if (d2 > 0) {
                const bool hit = sn.has(q[v][a]);
                FMix mh{&models->hit[j ? 1 : 0][2 * on + (d2 >= 2)][ctx], &models->hit_p[j ? 1 : 0][2 * on + (d2 >= 2)][p.spread[j]]};
                enc.encode(mh, hit);
                if (hit) {
                  const int rk = sn.rank(pred[a], q[v][a]) - on;
                  Bit* sm = models->idx[j ? 1 : 0][std::max(0, std::min(d2, 4) - 2)];
                  for (int i = 0; i + 1 < d2; ++i) {
                    enc.encode(sm[std::min(i, 3)], rk > i);
                    if (rk == i) break;
                  }
                  rc[j] = 0;
                  continue;
                }
              }
              encode_res(models->r[j ? 1 : 0][ctx], partner(*models, p, j), mixw(*models, j), apm_row(*models, p, j), models->sgn[j ? 1 : 0][p.sctx[j]], r[j], true, enc);
              continue;
            }
          }
          encode_res(models->r[j ? 1 : 0][ctx], partner(*models, p, j), mixw(*models, j), apm_row(*models, p, j), models->sgn[j ? 1 : 0][p.sctx[j]], r[j], false, enc);
        }
        st.set_act(v, p.stored_act(rc));
        return true;
      },
      ms.rs);
}
void encode_mode(const Mesh& mesh, std::uint64_t manifold_faces, std::span<const std::uint32_t> opposite,
                 std::span<const IVec3> q, std::int32_t max_code, bool single, bool rotate, const Blend& w,
                 entropy::RangeEncoder& enc, const GeometryPriors* priors, int angle = 0, std::size_t limit = SIZE_MAX) {
  ModeState ms(q, priors, rotate, angle);
  encode_mode(mesh, manifold_faces, opposite, q, max_code, single, rotate, w, enc, limit, ms);
}

// The blend weights (for the given frame): per class and slot kind, the w in [-32, 31] minimising
// sum log2(1 + |r - w/32 u|) over the mesh (r = the slot residual of P = the mean of all parallelograms, u = the
// slots of M - P; about the Exp-Golomb length). Least squares was worse: the residuals of CAD meshes are mostly
// 0 with a few large ones at creases, which pull it off.
// `fit` holds the samples of the rotated pass (st, rs) so far (a trial's prefix, copied); with `go_on` the walk
// goes on from there to the first max(kStatsMin, V/kStatsDiv) vertices, as a fresh pass would (the samples
// depend on the geometry alone; without it, the prefix's walk stopped early, and so would a fresh one).
Blend blend_weights(const Mesh& mesh, std::uint64_t manifold_faces, std::span<const std::uint32_t> opposite,
                    std::span<const IVec3> q, std::int32_t max_code, FitPairs& fit, SeparateStore& st, RunState& rs,
                    bool go_on) {
  auto& pairs = fit.pairs;
  const std::size_t limit = std::max<std::size_t>(kStatsMin, q.size() / kStatsDiv);  // a sample is enough
  if (go_on) run(mesh.indices(), manifold_faces, opposite, q.size(), max_code, false, true, limit, st,
      [&](std::uint32_t v, const Prediction& p) {
        fit.add(p, q[v]);
        return true;
      }, rs);
  static const std::array<float, 1024> lg = [] {
    std::array<float, 1024> t{};
    for (int i = 0; i < 1024; ++i) t[i] = static_cast<float>(std::log2(1.0 + i));
    return t;
  }();
  Blend w{};
  for (int c = 0; c < 2 * kBlendClasses; ++c) {
    const auto& pc = pairs[c];
    if (pc.empty()) continue;
    const std::size_t stride = std::max<std::size_t>(1, pc.size() / 16384);  // a sample is enough
    // The costs of the weights t0, t0 + dt, ... (nt of them) in one pass over the pairs: one sum per weight, each
    // in pair order as a pass per weight would add them, so the floats (and the choice) are the same; one pass
    // instead of 24 (encode: fewer loads and loop steps; the sums are independent, so they interleave).
    constexpr int kMaxT = 16;
    auto costs = [&](int t0, int dt, int nt, float* sum) {
      float f[kMaxT];
      for (int i = 0; i < nt; ++i) f[i] = static_cast<float>(t0 + i * dt) / 32.0f, sum[i] = 0;
      for (std::size_t i = 0; i < pc.size(); i += stride) {
        const float a = pc[i].first, b = pc[i].second;
        for (int k = 0; k < nt; ++k) {
          const float r = std::abs(a - f[k] * b);
          sum[k] += r < 1023.0f ? lg[static_cast<std::size_t>(r + 0.5f)] : 10.0f + std::log2(r / 1024.0f);
        }
      }
    };
    // Coarse (step 4, t = 0 first) then fine search.
    float coarse[kMaxT] = {}, fine[kMaxT] = {};
    costs(-32, 4, 16, coarse);
    float best = coarse[8];  // t = 0
    int bt = 0;
    for (int i = 0; i < 16; ++i)
      if (const float x = coarse[i]; x < best) best = x, bt = -32 + 4 * i;
    const int lo = std::max(-32, bt - 3), hi = std::min(31, bt + 3);
    costs(lo, 1, hi - lo + 1, fine);
    for (int t = lo; t <= hi; ++t)
      if (const float x = fine[t - lo]; x < best) best = x, bt = t;
    w[c] = bt;
  }
  return w;
}

// Whether to code the residuals in the rotated frame: the smaller of the two encodings of the first
// max(kTrialMin, n/kTrialDiv) vertices in coding order. With `whole`, the winning trial is finished (resumed from
// its own state to the last vertex when it covered a prefix) and its stream moved there. The trials are
// computations on read-only inputs, each with its own models, store and output string; the blend fit the third
// needs goes on from the second's walk (a copy of its traversal state), so the second, the fit and the third run
// in sequence, on a second std::thread with threads > 1 while this one runs the first. The choice compares the
// same byte counts in the same order whatever the thread count, so the stream is identical.
bool choose_rotation(const Mesh& mesh, std::uint64_t manifold_faces, std::span<const std::uint32_t> opposite,
                     std::span<const IVec3> q, std::int32_t max_code, Blend& w, int& angle, std::string* whole,
                     unsigned threads, const GeometryPriors* priors, GeometryModelTally* tally = nullptr) {
  const std::size_t limit = std::max<std::size_t>(kTrialMin, q.size() / kTrialDiv);
  // Candidates: world axes without blend, rotated without blend, rotated with the fitted blend. A blend fitted
  // to the mean of all parallelograms lost on the CAD meshes (cheese +3 % in the world frame, fandisk +1.5 %
  // rotated): their encoder mostly drops the crease parallelograms.
  // Trial 3: rotated, with the angle prediction at weight kAngleWeight and a blend fitted to it.
  constexpr int kAngleWeight = 32;  // 24: 157209 B against 156972 (docs in the opening comment)
  constexpr int kT = 4;
  Blend ws[kT] = {};
  int angles[kT] = {0, 0, 0, kAngleWeight};
  std::string out[kT];
  std::size_t bytes[kT];
  // With `whole`, each trial keeps its encoder and state so that the winner can go on to the end.
  std::optional<entropy::RangeEncoder> encs[kT];
  std::unique_ptr<ModeState> states[kT];
  // Trial 1 (rotated, no blend) records the fit's samples for its prefix; the fit goes on from a copy of its
  // traversal (the walk of the prefix is not repeated).
  FitPairs fit;
  std::optional<SeparateStore> fit_st;
  std::optional<RunState> fit_rs;
  auto trial = [&](int t) {
    encs[t].emplace(out[t]);
    entropy::RangeEncoder& enc = *encs[t];
    states[t] = std::make_unique<ModeState>(q, priors, t != 0, angles[t]);
    encode_mode(mesh, manifold_faces, opposite, q, max_code, false, t != 0, ws[t], enc, limit, *states[t],
                t == 1 ? &fit : nullptr);
    if (t == 1) {
      fit_st.emplace(states[t]->st);
      fit_rs.emplace(states[t]->rs);
    }
    if (limit >= q.size() && whole) enc.finish();
    if (!whole && !tally) states[t].reset();
    bytes[t] = enc.bytes_so_far();
    // On a prefix, leave the weights' fixed cost out: the blend pays over the whole mesh.
    if (t >= 2 && limit < q.size()) bytes[t] -= std::min<std::size_t>(bytes[t], 2 * kBlendClasses * kBlendBits / 8);
  };
  auto fitted_trial = [&] {
    trial(1);
    const bool go_on = fit_rs->step >= std::min(limit, q.size());  // else the walk failed at that step
    ws[2] = blend_weights(mesh, manifold_faces, opposite, q, max_code, fit, *fit_st, *fit_rs, go_on);
    fit_st.reset();
    fit_rs.reset();
    trial(2);
  };
  // The angle trial: the blend fitted to its own prediction (a walk of the fit's sample from the start), then the
  // trial with it.
  auto angle_trial = [&] {
    FitPairs f;
    SeparateStore fs(const_cast<IVec3*>(q.data()), q.size());
    RunState frs(q.size());
    frs.angle = angles[3];
    ws[3] = blend_weights(mesh, manifold_faces, opposite, q, max_code, f, fs, frs, true);
    trial(3);
  };
  std::thread helper;
  if (threads > 1 && q.size() >= kParallelTrialMin) {
    try {
      helper = std::thread(fitted_trial);
    } catch (const std::system_error&) {  // no thread available: run it here
    }
  }
  trial(0);
  angle_trial();
  if (helper.joinable())
    helper.join();
  else
    fitted_trial();
  int best = 0;
  for (int t = 1; t < kT; ++t)
    if (bytes[t] < bytes[best]) best = t;
  w = ws[best];
  angle = angles[best];
  if (whole) {
    if (limit < q.size()) {
      // Resume the winner: the same models, order and encoder as a fresh pass would have at step `limit`.
      for (int t = 0; t < kT; ++t)
        if (t != best) states[t].reset();
      encode_mode(mesh, manifold_faces, opposite, q, max_code, false, best != 0, ws[best], *encs[best], SIZE_MAX,
                  *states[best]);
      encs[best]->finish();
    }
    *whole = std::move(out[best]);
  }
  if (tally && states[best]) add_tally(*states[best]->models, best != 0, *tally);
  return best != 0;
}

}  // namespace

int geometry_prior_family(std::size_t slot) {
  static const std::vector<std::uint8_t> fam = [] {
    std::vector<std::uint8_t> f(kGeometryPriorSlots);
    const auto m = std::make_unique<Models>();
    for_each_prior_slot(*m, [&](std::size_t s, int family, auto&) { f[s] = static_cast<std::uint8_t>(family); });
    return f;
  }();
  return slot < fam.size() ? fam[slot] : -1;
}

const GeometryPriors& default_geometry_priors() {
  static constexpr GeometryPriors kDefault{{geometry_priors::kP[0], geometry_priors::kP[1]},
                                           {geometry_priors::kN[0], geometry_priors::kN[1]}};
  return kDefault;
}

std::string encode_positions(const Mesh& mesh, std::uint64_t manifold_faces, std::span<const std::uint32_t> opposite,
                             std::span<const IVec3> q, std::int32_t max_code, unsigned threads) {
  return encode_positions_with(mesh, manifold_faces, opposite, q, max_code, &default_geometry_priors(), nullptr, threads);
}

std::string encode_positions_with(const Mesh& mesh, std::uint64_t manifold_faces, std::span<const std::uint32_t> opposite,
                                  std::span<const IVec3> q, std::int32_t max_code, const GeometryPriors* priors,
                                  GeometryModelTally* tally, unsigned threads) {
  // Mode 0 (mean of the selected parallelograms) only: with per-vertex selection, mode 1 (the creation triangle's
  // parallelogram) was larger on every corpus mesh (by 3-30 %), so trying it would double the encode time for
  // nothing. The decoder still reads both.
  std::string out;
  Blend w;
  int angle = 0;
  const bool rotate = choose_rotation(mesh, manifold_faces, opposite, q, max_code, w, angle, &out, threads, priors, tally);
  if (!out.empty()) return out;
  entropy::RangeEncoder enc(out);
  encode_mode(mesh, manifold_faces, opposite, q, max_code, false, rotate, w, enc, priors, angle);
  enc.finish();
  return out;
}

void encode_positions(const Mesh& mesh, std::uint64_t manifold_faces, std::span<const std::uint32_t> opposite,
                      std::span<const IVec3> q, std::int32_t max_code, entropy::RangeEncoder& enc) {
  Blend w;
  const GeometryPriors* priors = &default_geometry_priors();
  int angle = 0;
  const bool rotate = choose_rotation(mesh, manifold_faces, opposite, q, max_code, w, angle, nullptr, 1, priors);
  encode_mode(mesh, manifold_faces, opposite, q, max_code, false, rotate, w, enc, priors, angle);
}

namespace {

// Decodes n vertices into the store.
template <class Store>
Status decode_into(std::span<const VertexId> corners, std::uint64_t manifold_faces, std::span<const std::uint32_t> opposite,
                   std::size_t n, std::int32_t max_code, entropy::RangeDecoder& dec, Store& st) {
  bool out_of_grid = false;
  const bool single = dec.decode_direct(1) != 0;
  const bool rotate = dec.decode_direct(1) != 0;
  const auto models = make_models(&default_geometry_priors(), rotate);
  Blend w{};
  if (rotate && dec.decode_direct(1))
    for (int c = 0; c < 2 * kBlendClasses; ++c) w[c] = static_cast<int>(dec.decode_direct(kBlendBits)) - 32;
  RunState rs(n);
  if (rotate && dec.decode_direct(1)) rs.angle = 8 * (static_cast<int>(dec.decode_direct(2)) + 1);
  const bool ok = run(corners, manifold_faces, opposite, n, max_code, single, rotate, n, st,
                      [&](std::uint32_t v, const Prediction& p) {
                        IVec3 pred = p.pred;
                        if (p.selectable && dec.decode(models->all[p.n])) {
                          const unsigned m = models->subset[p.n].decode(dec);
                          const unsigned full = (1u << p.n) - 1u;
                          if (m == 0 || m >= full) return false;  // never written: corrupt stream
                          pred = p.subset_mean(m, max_code);
                        }
                        IVec3 r{0, 0, 0}, x{0, 0, 0};
                        IVec3 rc{0, 0, 0};
                        for (int j = 0; j < 3; ++j) {
                          const int ctx = axis_ctx(p, rc, j);
                          if (p.snap) {
                            const int a = p.axis[j];
                            if (p.nn) {
                              const Snap sn(p, a);
                              const bool on = sn.has(pred[a]);
                              const int d2 = sn.distinct - on;
                              const int zc = 2 * on + (sn.distinct >= 2), hc = 2 * on + (d2 >= 2);
                              FMix mz{&models->zero[j ? 1 : 0][zc][ctx], &models->zero_p[j ? 1 : 0][zc][p.spread[j]]};
                              if (!dec.decode(mz)) continue;
                              FMix mh{&models->hit[j ? 1 : 0][hc][ctx], &models->hit_p[j ? 1 : 0][hc][p.spread[j]]};
                              if (d2 > 0 && dec.decode(mh)) {
                                int rk = 0;  // truncated unary: always < d2
                                Bit* sm = models->idx[j ? 1 : 0][std::max(0, std::min(d2, 4) - 2)];
                                while (rk + 1 < d2 && dec.decode(sm[std::min(rk, 3)])) ++rk;
                                r[j] = sn.value(pred[a], rk + on) - pred[a];
                                continue;
                              }
                              r[j] = rc[j] = decode_res(models->r[j ? 1 : 0][ctx], partner(*models, p, j), mixw(*models, j), apm_row(*models, p, j), models->sgn[j ? 1 : 0][p.sctx[j]], true, dec);
                              continue;
                            }
                          }
                          r[j] = decode_res(models->r[j ? 1 : 0][ctx], partner(*models, p, j), mixw(*models, j), apm_row(*models, p, j), models->sgn[j ? 1 : 0][p.sctx[j]], false, dec);
                          rc[j] = r[j];
                        }
                        const IVec3 off = blend_offset(p, w, pred);
                        IVec3 rs;
                        for (int j = 0; j < 3; ++j) rs[j] = r[j] + off[j];  // |r| < 2^25, |off| <= 2^21
                        const std::array<std::int64_t, 3> d = p.from_slots(rs);
                        for (int k = 0; k < 3; ++k) {
                          const std::int64_t c = static_cast<std::int64_t>(pred[k]) + d[k];
                          if (c < 0 || c > max_code) {
                            out_of_grid = true;
                            return false;
                          }
                          x[k] = static_cast<std::int32_t>(c);
                        }
                        if (dec.overrun()) return false;
                        st.set(v, x, p.stored_act(rc));
                        return true;
                      }, rs);
  if (dec.overrun()) return make_error(ErrorCode::kTruncated, "geometry section: stream ends early");
  if (out_of_grid) return make_error(ErrorCode::kCorrupt, "geometry section: a position leaves the quantization grid");
  if (!ok) return make_error(ErrorCode::kCorrupt, "geometry section: corrupt parallelogram choice or corner table");
  return {};
}

}  // namespace

Status decode_positions(const Mesh& mesh, std::uint64_t manifold_faces, std::span<const std::uint32_t> opposite,
                        std::size_t n, std::int32_t max_code, entropy::RangeDecoder& dec, std::vector<IVec3>& q) {
  q.assign(n, IVec3{0, 0, 0});
  SeparateStore st(q.data(), n);
  return decode_into(mesh.indices(), manifold_faces, opposite, n, max_code, dec, st);
}

Status decode_position_codes(std::span<const VertexId> corners, std::uint64_t manifold_faces, std::span<const std::uint32_t> opposite,
                             std::int32_t max_code, entropy::RangeDecoder& dec, std::span<Vec3f> codes) {
  if (max_code < 0 || max_code >= (1 << 24))
    return make_error(ErrorCode::kInvalidInput, "decode_position_codes: codes must stay below 2^24");
  SlotStore st(codes.data(), codes.size());
  return decode_into(corners, manifold_faces, opposite, codes.size(), max_code, dec, st);
}

}  // namespace tessera::codec
