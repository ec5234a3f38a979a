// Ranking of candidate third vertices at a gate (Huang, Hua, Wang & Bao, "Geometry Based Connectivity
// Compression of Triangle Mesh", Zhejiang University): the simplified ball-pivoting rule after the document's
// local rescaling, answered through spatial grids so that only candidates near the gate are scored.
//
// Contract: for gate n (a = its vertex, b = the next one, c = the third vertex of its active triangle) every
// candidate X (a front occurrence in the Front's grid, or in positions-first mode an unvisited vertex of the
// PointGrid) whose final id is neither a's nor b's gets the key (tier, cos, fid, node): cos = cosine of the
// angle at X' subtended by a'b' in the rescaled frame (project on the plane of abc, area-preserving affine map
// of abc onto the regular triangle, heights kept), tier 1 when X' lies behind the gate on the active triangle's
// side (within 45 degrees of its plane), else 0. Keys are totally ordered (smaller = better). rank_of() and kth()
// give exactly the brute-force answer (a ranking of every candidate) while scoring only candidates inside the
// ball that must contain every better one (the locus of points seeing a'b' under an angle >= theta lies within
// |a'b'| / (2 tan(theta/2)) of its midpoint, mapped back through the smallest singular value of the affine map).
// Scores are deterministic functions of integer positions and ids: encoder and decoder agree exactly.
#pragma once

#include <cstdint>
#include <vector>

#include "tessera/codec/guided/front.h"

namespace tessera::codec::guided {

// Candidates behind the gate (tier 1) compete with the angle they would need to have in front of it:
// key = 1 - kBehindWeight * (1 - cos), so they rank after in-front candidates of similar angle but ranks stay
// local (every key <= K lies in the ball of cos <= K).
constexpr double kBehindWeight = 0.04;

struct Cand {
  double cos = 2.0;
  double key = 2.0;  // the ranking value: smaller is better
  std::uint32_t tier = 1;
  std::uint32_t fid = kNone;
  std::uint32_t node = kNone;  // kNone: an unvisited vertex of the PointGrid (fid = its id)
};
inline bool better(const Cand& x, const Cand& y) {
  if (x.key != y.key) return x.key < y.key;
  if (x.fid != y.fid) return x.fid < y.fid;
  return x.node < y.node;
}

// The document's insert threshold: rank 0 with cos above this (or none in front of the gate) predicts a new vertex.
constexpr double kInsertCos = 0.6;
// Tier-0 candidates up to this cosine are looked at for the code contexts (models.h).
constexpr double kContextCos = 0.75;

// All vertices of positions-first mode in static CSR grids (cells of 2^shift, 2^(shift+2), ... units: a query
// takes the finest level whose cells cover its ball in few cells), with a live (unvisited) flag each.
struct PointGrid {
  struct Level {
    int shift = 0;
    CellTable cells;
    std::vector<std::uint32_t> begin, items;
  };
  const IVec3* pos = nullptr;
  std::uint32_t n = 0;
  std::vector<Level> levels;
  std::vector<std::uint8_t> live;
  std::uint32_t live_count = 0;
  void build(const IVec3* positions, std::uint32_t count, int cell_shift, int bits);
  void kill(std::uint32_t v) {
    if (live[v]) live[v] = 0, --live_count;
  }
};

// Local frame of a gate.
struct Frame {
  double A[3] = {0, 0, 0}, e1[3] = {1, 0, 0}, e2[3] = {0, 1, 0}, nn[3] = {0, 0, 1};
  double m00 = 1, m01 = 0, m11 = 1, r = 0, inv_smin = 1, mid[3] = {0, 0, 0};
  bool flat = false, zero = false;
  void init(const IVec3& a, const IVec3& b, const IVec3& c);
  void score(const IVec3& x, Cand& out) const;
  // Radius (quantized units, with margin) of the ball around the gate's midpoint holding every point of cos <= c;
  // a negative value when unbounded.
  double radius_for_cos(double c) const;
};

// Work bound of one traversal, shared by the encoder and the decoder. The ranking is O(1) per gate only while
// the local sampling density is bounded; on clustered or coincident vertices every gate scores much of the front
// and the traversal turns quadratic, and a stream of a hundred bytes can announce such a mesh (a saturated
// model codes a face in ~1/9400 byte). So the candidates scored by begin() — the same on both sides, as the
// traversal is — are capped by both the mesh's size and the stream's size: the encoder refuses a mesh over the
// cap (kLimit: use another codec), the decoder rejects a stream over it (kCorrupt). On the corpus, the total
// work is 11-163 candidates per face and vertex (interleaved) and up to 1,240 (positions-first, cheese), and at
// most 1,300 per stream byte. The decoder also caps all its scoring (rank lookups included) at
// kDecodeWorkFactor budgets; the encoder refuses above kEncodeWorkFactor so that every stream it writes stays
// inside the decoder's cap (the decoder's total was at most 1.42x the encoder's on the corpus).
inline std::uint64_t ranking_budget_for_size(std::uint64_t faces, std::uint64_t vertices) {
  return (std::uint64_t{1} << 20) + 2048 * (faces + vertices);
}
inline std::uint64_t ranking_budget(std::uint64_t faces, std::uint64_t vertices, std::uint64_t stream_bytes) {
  const std::uint64_t by_bytes = (std::uint64_t{1} << 20) + 8192 * stream_bytes;
  return by_bytes < ranking_budget_for_size(faces, vertices) ? by_bytes : ranking_budget_for_size(faces, vertices);
}
constexpr std::uint64_t kEncodeWorkFactor = 2, kDecodeWorkFactor = 4;

class Ranker {
 public:
  Ranker(const Front& front, const PointGrid* points, std::int32_t max_code, bool brute_force)
      : f_(front), pts_(points), max_code_(max_code), brute_(brute_force) {}
  // Sets up gate n; then near() lists the candidates with key <= kInsertCos, best first.
  void begin(std::uint32_t n);
  const std::vector<Cand>& near() const { return near_; }
  // Smallest key if <= kContextCos, else 2.
  double best_context_cos() const { return best_ctx_cos_; }
  const Frame& frame() const { return fr_; }
  Cand score_node(std::uint32_t node) const;
  Cand score_point(std::uint32_t v) const;
  // Number of candidates better than d (d itself a candidate).
  std::uint32_t rank_of(const Cand& d);
  // The candidate of rank k; false if there are at most k candidates.
  bool kth(std::uint32_t k, Cand& out);
  // The coded order: the rule's rank 0, then the gate's loop neighbours next[next[gate]] and prev[gate] when they
  // are candidates (the corners of the front that Edgebreaker's R and L close, the rule's most common miss), then
  // every other candidate in rule order. position_of(d) is d's place in it; at_position(k) inverts it (false when
  // there are at most k candidates).
  std::uint64_t position_of(const Cand& d);
  bool at_position(std::uint64_t k, Cand& out);
  std::uint64_t scored = 0, brute_queries = 0;  // work counters (tests, docs)
  std::uint64_t begin_scored = 0;  // the part of `scored` spent in begin(): the same in encoder and decoder

 private:
  // Appends every candidate with key <= c (exactly the global set), by grid or exhaustively.
  void gather(double c, std::vector<Cand>& out);
  void gather_all(std::vector<Cand>& out);
  template <class F>
  void each_in_ball(double radius, F&& f, bool& exhaustive);
  const Front& f_;
  const PointGrid* pts_;
  std::int32_t max_code_;
  bool brute_;
  Frame fr_;
  bool setup_specials();  // best_ and specials_; false if there is no candidate at all
  std::uint32_t fa_ = kNone, fb_ = kNone, gate_ = kNone;
  Cand best_;
  double best_ctx_cos_ = 2.0;
  std::uint32_t specials_[2] = {kNone, kNone}, num_specials_ = 0;
  std::vector<Cand> near_, buf_;
};

}  // namespace tessera::codec::guided
