// Shelling-order connectivity coding: the encoder grows a set of emitted triangles across the edges of its
// boundary, the decoder replays the same growth from the 2-bit codes.
//
// Follows L. De Floriani, P. Magillo, E. Puppo, "Compressing triangulated irregular networks" / "A compression
// method based on shelling" (1998; seed 000, slides 46-52): start from a triangle, loop on the edges of the
// current polygon, try to add the triangle externally adjacent to each edge and send SKIP, VERTEX (new vertex),
// LEFT or RIGHT (the triangle closes with the polygon edge before / after the examined one); every vertex is sent
// once and every edge examined once. The encoder only takes shelling moves (the union stays a disk: a VERTEX
// whose vertex is already on the polygon is deferred with SKIP, and such a triangle is emitted later by LEFT /
// RIGHT from its other edge, which is examined when it appears).
// Departures: (1) the polygon is a set of node cycles sharing one stack of edges to examine, and a VERTEX
// may name an already known vertex (an escape: its first-use number, and which of its polygon nodes the new
// triangle attaches to, or none): attaching to a node splits a cycle or merges two, which is how handles (genus),
// pinched and non-manifold vertices and touching components are coded, so the paper's "cut into simply
// connected pieces" costs a few escapes instead of duplicated vertices; (2) when the stack runs dry with faces
// left, a restart names an earlier SKIP whose edge is re-examined (the encoder then escapes instead of skipping)
// or seeds a new piece with an explicit triangle whose vertices may be known; (3) edges are glued only where exactly two
// faces share them with opposite orientations (the single-rate codec's rule, closed_mesh.h), so any input works;
// degenerate faces are listed explicitly at the end; (4) codes are range coded (entropy/range_coder.h) in the
// context of the previous code and of how many emitted triangles the edge's endpoints already have, instead of
// the paper's fixed 2 bits.
#include "tessera/codec/shelling/shelling.h"

#include <algorithm>
#include <cassert>
#include <optional>

#include <fmt/format.h>

#include "tessera/entropy/range_coder.h"

namespace tessera::shelling {
namespace {

using Tri = std::array<std::uint32_t, 3>;
constexpr std::uint32_t kNil = 0xFFFFFFFFu;
constexpr int kPrevCodes = 5;  // SKIP, VERTEX, LEFT, RIGHT, "after a restart or seed"
constexpr int kBuckets = 6;

// Boundary of the emitted triangles: node n stands for the directed edge v(n) -> v(next(n)); the emitted
// triangle owning that edge lies on its left, the triangle still to come on its right. Shared bit for bit by the
// encoder and the decoder, so both see the same queue and the same contexts.
class Polygon {
 public:
  struct Node {
    std::uint32_t v = kNil, next = kNil, prev = kNil, list_pos = 0;
    bool live = false, queued = false;
  };

  std::uint32_t add_vertex() {
    live_of_.emplace_back();
    covered_.push_back(0);
    return static_cast<std::uint32_t>(covered_.size() - 1);
  }
  std::uint32_t num_vertices() const { return static_cast<std::uint32_t>(covered_.size()); }
  const Node& node(std::uint32_t n) const { return nodes_[n]; }
  std::size_t num_nodes() const { return nodes_.size(); }
  const std::vector<std::uint32_t>& live_nodes(std::uint32_t v) const { return live_of_[v]; }
  std::uint32_t covered(std::uint32_t v) const { return covered_[v]; }
  bool three_cycle(std::uint32_t a) const { return nodes_[nodes_[nodes_[a].next].next].next == a; }

  void push(std::uint32_t n) {
    if (nodes_[n].queued) return;
    nodes_[n].queued = true;
    queue_.push_back(n);
  }
  // The next live node to examine, or kNil when none is left. LIFO (the default): the most recently queued, so
  // the growth follows the edges it has just created, which keeps the codes regular; FIFO: rings around the
  // seed, closer to the paper's loop (fewer SKIPs, but ~10% more coded bits on the dev corpus).
  std::uint32_t pop() {
    while (head_ < queue_.size()) {
      std::uint32_t n;
      if (fifo_) {
        n = queue_[head_++];
      } else {
        n = queue_.back();
        queue_.pop_back();
      }
      nodes_[n].queued = false;
      if (nodes_[n].live) return n;
    }
    queue_.clear();
    head_ = 0;
    return kNil;
  }
  void set_fifo(bool fifo) { fifo_ = fifo; }

  // Each operation returns the emitted triangle (in its own orientation) and leaves the edges whose triangle on
  // the right may have changed in the queue. Preconditions (checked by the callers): the three vertices differ.
  Tri seed(std::uint32_t x, std::uint32_t y, std::uint32_t z, std::uint32_t out[3]) {
    out[0] = make_node(x);
    out[1] = make_node(y);
    out[2] = make_node(z);
    for (int i = 0; i < 3; ++i) {
      nodes_[out[i]].next = out[(i + 1) % 3];
      nodes_[out[i]].prev = out[(i + 2) % 3];
      push(out[i]);
    }
    return emit({x, y, z});
  }
  // The triangle across edge a->b with vertex w, on a fresh node between a and b. Returns the new node (w -> b).
  std::uint32_t vertex(std::uint32_t a, std::uint32_t w, Tri& t) {
    const std::uint32_t b = nodes_[a].next;
    const std::uint32_t wn = make_node(w);
    nodes_[wn].prev = a;
    nodes_[wn].next = b;
    nodes_[a].next = wn;
    nodes_[b].prev = wn;
    push(a);
    push(wn);
    t = emit({nodes_[b].v, nodes_[a].v, w});
    return wn;
  }
  // The triangle across a->b whose third vertex is the existing node j: a -> j keeps j's cycle, and a new node
  // j' of the same vertex continues j's old predecessor into b. Splits a cycle when j is on a's, merges two
  // cycles otherwise. Returns j'.
  std::uint32_t join(std::uint32_t a, std::uint32_t j, Tri& t) {
    const std::uint32_t b = nodes_[a].next;
    const std::uint32_t p = nodes_[j].prev;
    const std::uint32_t w = nodes_[j].v;
    const std::uint32_t j2 = make_node(w);
    nodes_[a].next = j;
    nodes_[j].prev = a;
    nodes_[p].next = j2;
    nodes_[j2].prev = p;
    nodes_[j2].next = b;
    nodes_[b].prev = j2;
    push(a);
    push(j2);
    t = emit({nodes_[b].v, nodes_[a].v, w});
    return j2;
  }
  // LEFT: the triangle (b, a, p) with p = prev(a); a leaves the polygon. On a three-node cycle it closes it.
  Tri left(std::uint32_t a) {
    const std::uint32_t p = nodes_[a].prev, b = nodes_[a].next;
    const Tri t = emit({nodes_[b].v, nodes_[a].v, nodes_[p].v});
    if (three_cycle(a)) {
      kill(a);
      kill(b);
      kill(p);
      return t;
    }
    nodes_[p].next = b;
    nodes_[b].prev = p;
    kill(a);
    push(p);
    return t;
  }
  // RIGHT: the triangle (b, a, q) with q = next(b); b leaves the polygon.
  Tri right(std::uint32_t a) {
    const std::uint32_t b = nodes_[a].next, q = nodes_[b].next;
    const Tri t = emit({nodes_[b].v, nodes_[a].v, nodes_[q].v});
    if (three_cycle(a)) {
      kill(a);
      kill(b);
      kill(q);
      return t;
    }
    nodes_[a].next = q;
    nodes_[q].prev = a;
    kill(b);
    push(a);
    return t;
  }

 private:
  std::uint32_t make_node(std::uint32_t v) {
    Node n;
    n.v = v;
    n.live = true;
    n.list_pos = static_cast<std::uint32_t>(live_of_[v].size());
    const std::uint32_t id = static_cast<std::uint32_t>(nodes_.size());
    live_of_[v].push_back(id);
    nodes_.push_back(n);
    return id;
  }
  void kill(std::uint32_t n) {
    Node& x = nodes_[n];
    auto& list = live_of_[x.v];
    const std::uint32_t last = list.back();
    list[x.list_pos] = last;
    nodes_[last].list_pos = x.list_pos;
    list.pop_back();
    x.live = false;
  }
  Tri emit(Tri t) {
    for (std::uint32_t v : t) ++covered_[v];
    return t;
  }

  std::vector<Node> nodes_;
  std::vector<std::vector<std::uint32_t>> live_of_;
  std::vector<std::uint32_t> covered_;
  std::vector<std::uint32_t> queue_;
  std::size_t head_ = 0;  // FIFO only
  bool fifo_ = false;
};

// Emitted triangles around a polygon vertex, in classes <= 1, 2, 3, 4, 5, >= 6: a vertex with many is likely
// to be closed (LEFT for the edge's start, RIGHT for its end) soon.
int bucket(std::uint32_t covered) { return covered <= 1 ? 0 : covered >= 6 ? 5 : static_cast<int>(covered) - 1; }

struct Models {
  entropy::SymbolModel<2> code[kPrevCodes * kBuckets * kBuckets];
  entropy::BitModel known;         // after VERTEX: the vertex is already known (escape)
  entropy::BitModel restart_seed;  // at a restart: 1 = seed triangle, 0 = re-examine a node
  entropy::BitModel seed_known;
  entropy::BitModel degenerate_known;
  entropy::UIntModel<32, 2> choice;      // escape: 0 = fresh node, k = k-th live node of the vertex
  entropy::UIntModel<32, 3> restart_ref;  // restart: which SKIP, counted back from the most recent one
  entropy::UIntModel<32, 2> count;       // degenerate face count
  int context = 2;

  entropy::SymbolModel<2>& code_model(int prev, const Polygon& poly, std::uint32_t a) {
    if (context == 0) return code[0];
    if (context == 1) return code[prev];
    const auto& n = poly.node(a);
    const int ba = bucket(poly.covered(n.v)), bb = bucket(poly.covered(poly.node(n.next).v));
    return code[(prev * kBuckets + ba) * kBuckets + bb];
  }
};

std::uint32_t nxt(std::uint32_t c) { return c % 3 == 2 ? c - 2 : c + 1; }
std::uint32_t prv(std::uint32_t c) { return c % 3 == 0 ? c + 2 : c - 1; }

int bits_for(std::uint32_t n) { return n <= 1 ? 0 : entropy::bit_length(n - 1); }

void put_uniform(entropy::RangeEncoder& enc, std::uint32_t value, std::uint32_t n) {
  const int nb = bits_for(n);
  if (nb > 16) {
    enc.encode_direct(value >> 16, nb - 16);
    enc.encode_direct(value & 0xFFFFu, 16);
  } else if (nb > 0) {
    enc.encode_direct(value, nb);
  }
}

std::uint32_t get_uniform(entropy::RangeDecoder& dec, std::uint32_t n) {
  const int nb = bits_for(n);
  if (nb > 16) {
    const std::uint32_t hi = dec.decode_direct(nb - 16);
    return (hi << 16) | dec.decode_direct(16);
  }
  return nb > 0 ? dec.decode_direct(nb) : 0;
}

class Encoder {
 public:
  Encoder(const Mesh& mesh, const ShellingOptions& options) : mesh_(mesh) {
    models_.context = options.context;
    fifo_ = options.fifo;
    poly_.set_fifo(fifo_);
  }

  Result<EncodedShelling> run() {
    prepare();
    enc_.emplace(out_.bytes);
    out_.bytes.push_back(static_cast<char>(models_.context | (fifo_ ? 4 : 0)));
    auto& enc = *enc_;
    models_.count.encode(enc, static_cast<std::uint32_t>(degenerate_.size()));
    const std::uint32_t nf = static_cast<std::uint32_t>(cv_.size() / 3);
    int prev = kPrevCodes - 1;
    std::uint32_t forced = kNil;
    while (emitted_ < nf) {
      std::uint32_t a = poly_.pop();
      if (a == kNil) {
        prev = kPrevCodes - 1;
        if (emitted_ > 0) {
          const std::uint32_t x = restart_candidate();
          enc.encode(models_.restart_seed, x == kNil);
          if (x != kNil) {
            models_.restart_ref.encode(enc, static_cast<std::uint32_t>(skip_hist_.size() - 1 - last_skip_[x]));
            ++out_.stats.restarts;
            poly_.push(x);
            forced = x;
            continue;
          }
        }
        seed();
        continue;
      }
      prev = static_cast<int>(examine(a, a == forced, prev));
      forced = kNil;
    }
    for (const Tri& t : degenerate_) {
      for (std::uint32_t v : t) {
        const bool known = num_of_[v] != kNil;
        enc.encode(models_.degenerate_known, known);
        if (known) put_uniform(enc, num_of_[v], poly_.num_vertices());
        else number(v);
      }
    }
    enc.finish();
    out_.stats.triangles = nf;
    out_.stats.degenerate = degenerate_.size();
    out_.stats.vertices = out_.vertex_order.size();
    out_.stats.coded_bits = 8 * out_.bytes.size();
    return std::move(out_);
  }

 private:
  void prepare() {
    const std::size_t nv = mesh_.num_vertices();
    for (std::size_t f = 0; f < mesh_.num_faces(); ++f) {
      const auto t = mesh_.triangle(FaceId(static_cast<std::uint32_t>(f)));
      const Tri x{t[0].value, t[1].value, t[2].value};
      if (x[0] == x[1] || x[1] == x[2] || x[0] == x[2]) {
        degenerate_.push_back(x);
        continue;
      }
      cv_.insert(cv_.end(), x.begin(), x.end());
    }
    // Half-edge c runs v(c) -> v(next(c)); its twin is the reversed half-edge of the one other face on that edge,
    // where exactly two faces share the edge with opposite orientations. Half-edges are bucketed by their smaller
    // endpoint (counting sort), then sorted by the larger one inside each bucket: O(F log d).
    const std::uint32_t nc = static_cast<std::uint32_t>(cv_.size());
    auto lo = [&](std::uint32_t c) { return std::min(cv_[c], cv_[nxt(c)]); };
    auto hi = [&](std::uint32_t c) { return std::max(cv_[c], cv_[nxt(c)]); };
    std::vector<std::uint32_t> start(nv + 1, 0), order(nc);
    for (std::uint32_t c = 0; c < nc; ++c) ++start[lo(c) + 1];
    for (std::size_t v = 0; v < nv; ++v) start[v + 1] += start[v];
    {
      std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
      for (std::uint32_t c = 0; c < nc; ++c) order[fill[lo(c)]++] = c;
    }
    twin_.assign(nc, kNil);
    for (std::size_t v = 0; v < nv; ++v) {
      auto* b = order.data() + start[v];
      auto* e = order.data() + start[v + 1];
      std::sort(b, e, [&](std::uint32_t x, std::uint32_t y) { return hi(x) != hi(y) ? hi(x) < hi(y) : x < y; });
      for (auto* g = b; g < e;) {
        auto* h = g;
        while (h < e && hi(*h) == hi(*g)) ++h;
        if (h - g == 2 && cv_[g[0]] != cv_[g[1]]) {
          twin_[g[0]] = g[1];
          twin_[g[1]] = g[0];
        }
        g = h;
      }
    }
    covered_.assign(nc / 3, 0);
    node_of_he_.assign(nc, kNil);
    num_of_.assign(nv, kNil);
  }

  std::uint32_t number(std::uint32_t v) {
    num_of_[v] = poly_.add_vertex();
    out_.vertex_order.push_back(v);
    return num_of_[v];
  }
  void set_he(std::uint32_t n, std::uint32_t h) {
    if (he_.size() <= n) he_.resize(poly_.num_nodes(), kNil);
    he_[n] = h;
    node_of_he_[h] = n;
  }
  bool node_has(std::uint32_t n, std::uint32_t h) const {
    return n != kNil && n < he_.size() && poly_.node(n).live && he_[n] == h;
  }

  void seed() {
    while (covered_[scan_]) ++scan_;
    const std::uint32_t f = scan_;
    std::uint32_t num[3];
    for (int i = 0; i < 3; ++i) {
      const std::uint32_t v = cv_[3 * f + i];
      const bool known = num_of_[v] != kNil;
      enc_->encode(models_.seed_known, known);
      if (known) put_uniform(*enc_, num_of_[v], poly_.num_vertices());
      num[i] = known ? num_of_[v] : number(v);
    }
    std::uint32_t nodes[3];
    poly_.seed(num[0], num[1], num[2], nodes);
    for (int i = 0; i < 3; ++i) set_he(nodes[i], 3 * f + i);
    covered_[f] = 1;
    ++emitted_;
    ++out_.stats.seeds;
  }

  void note_skip(std::uint32_t a) {
    if (last_skip_.size() <= a) last_skip_.resize(poly_.num_nodes(), 0);
    last_skip_[a] = static_cast<std::uint32_t>(skip_hist_.size());
    skip_hist_.push_back(a);
  }

  // A deferred node whose triangle is still to come (the queue is empty, so it has been examined since its last
  // change and every such node was deferred), or kNil: then a new piece starts.
  std::uint32_t restart_candidate() {
    while (!deferred_.empty()) {
      const std::uint32_t x = deferred_.back();
      deferred_.pop_back();
      if (!poly_.node(x).live) continue;
      const std::uint32_t tw = twin_[he_[x]];
      if (tw != kNil && !covered_[tw / 3]) return x;
    }
    return kNil;
  }

  // The polygon node the triangle across `tw` (third vertex numbered wn) should attach to: found by turning
  // around the vertex through triangles still to come until an emitted one is reached. kNil if none.
  std::uint32_t join_node(std::uint32_t tw, std::uint32_t wn) const {
    const std::uint32_t t = tw / 3;
    std::uint32_t cur = nxt(tw);  // a -> w, incoming at w
    for (std::size_t k = 0; k <= covered_.size(); ++k) {
      const std::uint32_t o = twin_[cur];  // w -> z
      if (o == kNil || o / 3 == t) break;
      if (covered_[o / 3]) {
        const std::uint32_t n = node_of_he_[o];
        if (node_has(n, o) && poly_.node(n).v == wn) return n;
        break;
      }
      cur = prv(o);
    }
    cur = prv(tw);  // w -> b, outgoing at w
    for (std::size_t k = 0; k <= covered_.size(); ++k) {
      const std::uint32_t o = twin_[cur];  // z -> w
      if (o == kNil || o / 3 == t) break;
      if (covered_[o / 3]) {
        const std::uint32_t n = node_of_he_[o];
        if (node_has(n, o)) {
          const std::uint32_t j = poly_.node(n).next;
          if (poly_.node(j).v == wn) return j;
        }
        break;
      }
      cur = nxt(o);
    }
    return kNil;
  }

  Code examine(std::uint32_t a, bool forced, int prev) {
    auto& enc = *enc_;
    auto& model = models_.code_model(prev, poly_, a);
    ++out_.stats.codes;
    const std::uint32_t tw = twin_[he_[a]];
    if (tw == kNil || covered_[tw / 3]) {
      assert(!forced);
      model.encode(enc, static_cast<std::uint32_t>(Code::kSkip));
      ++out_.stats.skip;
      note_skip(a);
      return Code::kSkip;
    }
    const std::uint32_t w = cv_[prv(tw)];
    const std::uint32_t a_he = nxt(tw), b_he = prv(tw);  // the triangle's a -> w and w -> b
    const std::uint32_t wn = num_of_[w];
    const auto& na = poly_.node(a);
    const std::uint32_t p = na.prev, b = na.next, q = poly_.node(b).next;
    bool left_ok = wn != kNil && poly_.node(p).v == wn && twin_[a_he] == he_[p];
    bool right_ok = wn != kNil && poly_.node(q).v == wn && twin_[b_he] == he_[b];
    if (poly_.three_cycle(a) && !(left_ok && right_ok)) left_ok = right_ok = false;
    Code code;
    std::uint32_t join = kNil;
    if (left_ok) {
      code = Code::kLeft;
    } else if (right_ok) {
      code = Code::kRight;
    } else if (wn == kNil) {
      code = Code::kVertex;
    } else {
      join = join_node(tw, wn);
      code = (join != kNil && !forced) ? Code::kSkip : Code::kVertex;
    }
    model.encode(enc, static_cast<std::uint32_t>(code));
    Tri t;
    switch (code) {
      case Code::kSkip:
        ++out_.stats.skip;
        deferred_.push_back(a);
        note_skip(a);
        return code;
      case Code::kLeft:
        ++out_.stats.left;
        if (!poly_.three_cycle(a)) set_he(p, b_he);
        poly_.left(a);
        break;
      case Code::kRight:
        ++out_.stats.right;
        if (!poly_.three_cycle(a)) set_he(a, a_he);
        poly_.right(a);
        break;
      case Code::kVertex: {
        ++out_.stats.vertex;
        enc.encode(models_.known, wn != kNil);
        std::uint32_t wnode;
        if (wn == kNil) {
          wnode = poly_.vertex(a, number(w), t);
        } else {
          ++out_.stats.escapes;
          put_uniform(enc, wn, poly_.num_vertices());
          const auto& list = poly_.live_nodes(wn);
          const std::uint32_t choice = join == kNil ? 0 : poly_.node(join).list_pos + 1;
          if (!list.empty()) models_.choice.encode(enc, choice);
          wnode = join == kNil ? poly_.vertex(a, wn, t) : poly_.join(a, join, t);
        }
        set_he(a, a_he);
        set_he(wnode, b_he);
        break;
      }
    }
    covered_[tw / 3] = 1;
    ++emitted_;
    return code;
  }

  const Mesh& mesh_;
  Models models_;
  EncodedShelling out_;
  std::optional<entropy::RangeEncoder> enc_;
  Polygon poly_;
  std::vector<std::uint32_t> cv_, twin_, node_of_he_, num_of_, he_, deferred_, skip_hist_, last_skip_;
  std::vector<std::uint8_t> covered_;
  std::vector<Tri> degenerate_;
  std::uint32_t emitted_ = 0, scan_ = 0;
  bool fifo_ = false;
};

class Decoder {
 public:
  Decoder(std::span<const std::uint8_t> bytes, int mode, std::uint64_t max_vertices)
      : dec_(bytes.data(), bytes.size()), max_vertices_(max_vertices) {
    models_.context = mode & 3;
    poly_.set_fifo((mode & 4) != 0);
  }

  Result<DecodedShelling> run(std::uint64_t max_triangles) {
    const std::uint32_t ndeg = models_.count.decode(dec_);
    if (ndeg > max_triangles)
      return corrupt(fmt::format("{} degenerate faces of {}", ndeg, max_triangles));
    const std::uint64_t nf = max_triangles - ndeg;
    const std::uint64_t max_codes = 4 * nf + 16;  // pushes: 3 per seed, <= 2 per face, 1 per restart
    std::uint64_t restarts = 0;
    int prev = kPrevCodes - 1;
    while (out_.triangles.size() < nf) {
      if (dec_.overrun()) return truncated();
      const std::uint32_t a = poly_.pop();
      if (a == kNil) {
        prev = kPrevCodes - 1;
        if (!out_.triangles.empty() && !dec_.decode(models_.restart_seed)) {
          if (++restarts > nf) return corrupt("more restarts than faces");
          const std::uint32_t k = models_.restart_ref.decode(dec_);
          if (k >= skip_hist_.size()) return corrupt(fmt::format("restart at SKIP {} of {}", k, skip_hist_.size()));
          const std::uint32_t x = skip_hist_[skip_hist_.size() - 1 - k];
          if (!poly_.node(x).live) return corrupt("restart at an edge that has left the polygon");
          poly_.push(x);
          ++out_.stats.restarts;
          continue;
        }
        TESSERA_TRY(seed());
        continue;
      }
      if (++out_.stats.codes > max_codes) return corrupt("more codes than the face count allows");
      const auto code = static_cast<Code>(models_.code_model(prev, poly_, a).decode(dec_));
      prev = static_cast<int>(code);
      if (code == Code::kSkip) skip_hist_.push_back(a);
      TESSERA_TRY(apply(a, code));
    }
    for (std::uint32_t i = 0; i < ndeg; ++i) {
      Tri t;
      for (auto& v : t) {
        if (dec_.decode(models_.degenerate_known)) {
          TESSERA_TRY(known_vertex(v));
        } else {
          TESSERA_TRY(new_vertex(v));
        }
      }
      out_.triangles.push_back(t);
    }
    if (dec_.overrun()) return truncated();
    out_.vertices = poly_.num_vertices();
    out_.stats.triangles = nf;
    out_.stats.degenerate = ndeg;
    out_.stats.vertices = out_.vertices;
    return std::move(out_);
  }

 private:
  static Error corrupt(const std::string& what) { return Error{ErrorCode::kCorrupt, "shelling: " + what}; }
  static Error truncated() { return Error{ErrorCode::kTruncated, "shelling: stream ends early"}; }

  Status new_vertex(std::uint32_t& v) {
    if (poly_.num_vertices() >= max_vertices_) return corrupt("more vertices than the header declares");
    v = poly_.add_vertex();
    return {};
  }
  Status known_vertex(std::uint32_t& v) {
    if (poly_.num_vertices() == 0) return corrupt("vertex reference before any vertex");
    v = get_uniform(dec_, poly_.num_vertices());
    if (v >= poly_.num_vertices()) return corrupt(fmt::format("reference to vertex {} of {}", v, poly_.num_vertices()));
    return {};
  }
  Status seed() {
    std::uint32_t v[3];
    for (auto& x : v) {
      if (dec_.decode(models_.seed_known)) {
        TESSERA_TRY(known_vertex(x));
      } else {
        TESSERA_TRY(new_vertex(x));
      }
    }
    if (v[0] == v[1] || v[1] == v[2] || v[0] == v[2]) return corrupt("degenerate seed triangle");
    std::uint32_t nodes[3];
    out_.triangles.push_back(poly_.seed(v[0], v[1], v[2], nodes));
    ++out_.stats.seeds;
    return {};
  }
  Status apply(std::uint32_t a, Code code) {
    const auto& na = poly_.node(a);
    const std::uint32_t va = na.v, vb = poly_.node(na.next).v;
    Tri t;
    switch (code) {
      case Code::kSkip: ++out_.stats.skip; return {};
      case Code::kLeft: {
        const std::uint32_t w = poly_.node(na.prev).v;
        if (w == va || w == vb) return corrupt("LEFT on a degenerate corner");
        ++out_.stats.left;
        t = poly_.left(a);
        break;
      }
      case Code::kRight: {
        const std::uint32_t w = poly_.node(poly_.node(na.next).next).v;
        if (w == va || w == vb) return corrupt("RIGHT on a degenerate corner");
        ++out_.stats.right;
        t = poly_.right(a);
        break;
      }
      case Code::kVertex: {
        ++out_.stats.vertex;
        std::uint32_t w;
        if (!dec_.decode(models_.known)) {
          TESSERA_TRY(new_vertex(w));
          poly_.vertex(a, w, t);
          break;
        }
        ++out_.stats.escapes;
        TESSERA_TRY(known_vertex(w));
        if (w == va || w == vb) return corrupt("escape to an endpoint of the examined edge");
        const auto& list = poly_.live_nodes(w);
        const std::uint32_t choice = list.empty() ? 0 : models_.choice.decode(dec_);
        if (choice > list.size()) return corrupt(fmt::format("escape to node {} of {}", choice, list.size()));
        if (choice == 0) poly_.vertex(a, w, t);
        else poly_.join(a, list[choice - 1], t);
        break;
      }
    }
    out_.triangles.push_back(t);
    return {};
  }

  entropy::RangeDecoder dec_;
  std::uint64_t max_vertices_;
  Models models_;
  Polygon poly_;
  DecodedShelling out_;
  std::vector<std::uint32_t> skip_hist_;  // node of every SKIP, in order (restarts count back from the end)
};

}  // namespace

Result<EncodedShelling> encode_shelling(const Mesh& mesh, const ShellingOptions& options) {
  TESSERA_TRY(mesh.validate());
  if (!mesh.all_triangles()) return make_error(ErrorCode::kUnsupported, "shelling: triangle meshes only");
  if (options.context < 0 || options.context > 2)
    return make_error(ErrorCode::kInvalidInput, "shelling: context must be 0, 1 or 2");
  Encoder e(mesh, options);
  return e.run();
}

Result<DecodedShelling> decode_shelling(std::span<const std::uint8_t> bytes, std::uint64_t max_triangles,
                                        std::uint64_t max_vertices) {
  if (bytes.empty()) return make_error(ErrorCode::kTruncated, "shelling: empty stream");
  // No honest stream codes more than ~9400 binary decisions per byte, and every face needs at least one.
  if (max_triangles > (static_cast<std::uint64_t>(bytes.size()) + 8) * 9400)
    return make_error(ErrorCode::kCorrupt, "shelling: stream too short for the announced face count");
  if ((bytes[0] & 3) == 3 || bytes[0] > 7)
    return make_error(ErrorCode::kCorrupt, fmt::format("shelling: mode byte {}", bytes[0]));
  Decoder d(bytes.subspan(1), bytes[0], max_vertices);
  return d.run(max_triangles);
}

}  // namespace tessera::shelling
