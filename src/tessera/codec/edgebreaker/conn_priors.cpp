// Trained priors of the Edgebreaker connectivity models: apply_priors() sets every model of ConnModels from the
// tables in conn_priors.h before a connectivity stream is coded or decoded.
//
// The models are adaptive (WarmBitModel's warm-up counter, online-trained mixer weights, edgebreaker.h); started
// at p = 1/2 each mesh pays the learning of every context again (the second of two identical copies of bones
// codes its connectivity 7 % cheaper). The tables hold, per binary model, the mean over a training set of meshes
// outside the dev corpus of the probability the model ends with when it codes one mesh from 1/2 (weighted by
// its update count), and the mean final mixer weights: the initial state of PAQ-style adaptive context models
// trained on representative data. The probability is stored in the logistic (stretch) domain in 1/16 units,
// int8; the model still starts with update count 0, so its first update moves it half way to the bit seen. A
// stronger prior (a count n0 > 0 from a Beta fit to the meshes' spread) lost on the corpus (docs/format.md §6).
#include "tessera/codec/edgebreaker/conn_priors.h"

#include <algorithm>
#include <cstddef>

#include "tessera/codec/edgebreaker/edgebreaker.h"

namespace tessera::codec::eb {
namespace {
// The start probabilities are clamped so that whatever bits follow, a model's p stays in [39, 65497], the range
// of the plain adaptive model, on which the decoder's bound on the decisions a section can hold rests
// (format.md §4; from 1/2 the warm model stays in [143, 65393]): 64944 is the largest start from which a run of
// 0s (the warm-up shifts 1, 2, 2, 3, ...) ends at or below 65497, 600 the smallest from which a run of 1s ends at
// or above 39.
constexpr std::int32_t kMinStart = 600, kMaxStart = 64944;
}  // namespace

void apply_priors(ConnModels& m) { apply_priors(m, priors::kBits, priors::kWeights); }

void apply_priors(ConnModels& m, std::span<const std::int8_t> bits, std::span<const std::int32_t> weights) {
  std::size_t ib = 0, iw = 0;
  m.visit(
      [&](entropy::WarmBitModel& b) {
        if (ib >= bits.size()) return;  // a table of another shape (the tests check the sizes); empty: 1/2
        const std::int32_t x = bits[ib++];
        const std::int32_t p = x == 0 ? 32768 : squash(x * 16) * 16 + 8;  // 0: a context the training never saw
        b.fast = b.slow = static_cast<std::uint16_t>(std::clamp<std::int32_t>(p, kMinStart, kMaxStart));
        b.n = 0;
      },
      [&](std::int32_t& w) {
        if (iw < weights.size()) w = std::clamp(weights[iw++], -MixedBit<1>::kMaxWeight, MixedBit<1>::kMaxWeight);
      });
}

}  // namespace tessera::codec::eb
