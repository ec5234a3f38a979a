// Fast codec decoder: one forward pass over the CLERS(+M) symbols (Rossignac 1999, with the explicit S/M offsets
// and the loop stack of the default codec, codec/edgebreaker/decoder.cpp), then the geometry pass
// (fast_geometry.cpp) over the corner table it builds.
//
// The boundary of the decoded region is a pool of loop nodes (vertex, next, prev, the corner opposite the node's
// outgoing edge); C/L/R/E are O(1) pointer updates, S and M walk to the coded offset. Each new triangle
// T = (b, a, x) across the gate a -> b meets the conquered faces on the edges it shares with the loop; each such
// pair of faces is a parallelogram for the later of its two tips, recorded on the spot (fast_common.h), so the
// geometry pass needs neither an opposite-corner table nor fan walks. Departures from the default decoder: no
// valences, so no ear gate and no candidate filtering of the offsets; each symbol is one rANS lookup
// (entropy/rans.h).
// Safety: the face and vertex counts are checked against what the section sizes can justify before anything is
// reserved (a CLERS symbol costs at least log2(512 / 507) bits: bounded generously), every offset walk
// against the loop's tracked size, every loop operation against the loop size it needs, every id against the ids
// decoded so far; the decoder stops at the first read past a section's end (kTruncated).
#include <algorithm>
#include <bit>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <thread>

#if defined(__linux__)
#include <sched.h>
#endif

#include <fmt/format.h>

#include "tessera/codec/fast/fast_common.h"
#include "tessera/entropy/bytes.h"

namespace tessera::codec::fast {
namespace {

Error corrupt(const char* section, std::string what) {
  return make_error(ErrorCode::kCorrupt, fmt::format("{} section: {}", section, what));
}
Error truncated(const char* section) {
  return make_error(ErrorCode::kTruncated, fmt::format("{} section: stream ends early", section));
}

// Symbols a rANS part of `bytes` bytes can yield when no model has fewer than `active` symbols.
std::uint64_t justified(std::size_t bytes, int active) {
  // log2(4096 / (4097 - active)) bits per symbol at the least: 8 / that per byte (rounded up, generous).
  const std::uint64_t per_byte = active <= 2 ? 22800 : active <= 6 ? 4560 : 1520;
  return (static_cast<std::uint64_t>(bytes) + 4) * per_byte;
}

// Loop nodes, one record each (the linked-list steps touch one cache line per node).
constexpr std::uint64_t kSlotWindow = 2048;
// The frontier is published once it has moved this far (decoder only; 512 before session 10: with the geometry
// pass's lag 256 -> 64, `tessera decode --repeat 40` through a reused decoder, best of 3 rounds, loaded VM:
// bones 0.125 -> 0.105 ms, fandisk 0.328 -> 0.272, mannequin-devil 0.860 -> 0.710, camel 0.596 -> 0.510, cow
// 0.178 -> 0.169, cheese 0.686 -> 0.687; 128 / 256 in between).
constexpr std::uint64_t kPublishStep = 128;

struct Node {
  std::uint32_t vtx, next, prev, oc;
};
struct Pool {
  std::vector<Node> nodes;
  std::uint32_t free_head = kNone;  // released nodes, linked through their `next`
  std::uint16_t* occ = nullptr;     // per final id: its nodes on the loops (mod 2^16)
  __attribute__((always_inline)) std::uint32_t make(std::uint32_t v, std::uint32_t o) {
    if (v != kDummy) ++occ[v];
    if (free_head != kNone) {
      const std::uint32_t n = free_head;
      free_head = nodes[n].next;
      nodes[n].vtx = v;
      nodes[n].oc = o;
      return n;
    }
    nodes.push_back({v, 0, 0, o});
    return static_cast<std::uint32_t>(nodes.size() - 1);
  }
  __attribute__((always_inline)) void release(std::uint32_t n) {
    const std::uint32_t v = nodes[n].vtx;
    if (v != kDummy) --occ[v];
    nodes[n].next = free_head;
    free_head = n;
  }
};

}  // namespace

namespace {
Status decode_connectivity_impl(std::span<const std::uint8_t> bytes, const Limits& limits, const Pipeline* pipe,
                                Connectivity& out) {
  entropy::ByteReader br(bytes);
  std::uint64_t n_isolated, n_dummies, n_glue, n_degenerate, rans_size;
  if (!br.varint(n_isolated) || !br.varint(n_dummies) || !br.varint(n_glue) || !br.varint(n_degenerate) ||
      !br.varint(rans_size))
    return truncated("connectivity");
  if (rans_size > br.remaining()) return truncated("connectivity");
  const std::uint8_t* base = bytes.data() + br.offset();
  entropy::RansDecoder<> dec(base, static_cast<std::size_t>(rans_size));
  entropy::BitReader raw(base + rans_size, br.remaining() - static_cast<std::size_t>(rans_size));
  const std::uint64_t budget = justified(static_cast<std::size_t>(rans_size), 6);

  if (n_isolated > limits.num_vertices) return corrupt("connectivity", "isolated vertex count exceeds the vertex count");
  if (n_degenerate > limits.num_faces) return corrupt("connectivity", "degenerate face count exceeds the face count");
  const std::uint64_t real_faces = limits.num_faces - n_degenerate;
  if (real_faces > budget)
    return corrupt("connectivity", fmt::format("{} faces cannot come from {} bytes", real_faces, bytes.size()));
  const std::uint64_t mesh_vertices = limits.num_vertices - n_isolated;
  // Every traversal vertex but a piece's first three comes with a C symbol, and dummies and glued copies are
  // traversal vertices: all of them are bounded by the symbols.
  if (n_dummies > budget || n_glue > budget || mesh_vertices > 3 * real_faces + 3)
    return corrupt("connectivity", "more vertices than the stream can hold");
  const std::uint64_t trav_vertices = mesh_vertices + n_dummies + n_glue;
  if (trav_vertices > budget + 3 * real_faces) return corrupt("connectivity", "more vertices than the stream can hold");
  // A hole's fan has one face per boundary edge of a real face, so at most 3 real_faces dummy faces.
  const std::uint64_t max_faces = 4 * real_faces;

  out = Connectivity{};
  out.num_vertices = limits.num_vertices;
  out.isolated = n_isolated;
  // Sized up front (the counts are justified above) and written through pointers: the emit below is the
  // decoder's innermost step.
  auto& corners = out.corners;
  corners.resize(static_cast<std::size_t>(3 * limits.num_faces));
  const std::size_t nv = static_cast<std::size_t>(limits.num_vertices);
  out.pg.reset(new std::uint32_t[kMaxPg * nv]);
  out.pg_count.reset(new std::uint8_t[nv]);
  out.anchor.reset(new std::uint32_t[nv]);
  std::uint32_t* const pw = out.pg.get();
  std::uint8_t* const pc = out.pg_count.get();
  std::uint32_t* const aw = out.anchor.get();
  std::unique_ptr<std::uint8_t[]> done_store(new std::uint8_t[nv]);  // decoded faces per vertex (mod 256)
  std::uint8_t* const done = done_store.get();
  if (pipe && pipe->started) pipe->started(out);
  VertexId* const cw = corners.data();
  std::uint64_t nreal = 0;  // real faces emitted
  bool too_many = false;    // a real face beyond the header's count was decoded

  // The frontier: the vertices below it have their parallelogram slots closed (no record is added for them from
  // then on, on both sides), so a geometry pass may decode them while this pass goes on (fast_common.h). A vertex
  // closes when it is finished (created, no node left on any loop; `finished` is the first that is not) or once
  // kSlotWindow newer vertices exist, whichever comes first: a vertex left open on a stacked loop would otherwise
  // hold the frontier back for a long time.
  std::unique_ptr<std::uint16_t[]> occ_store(new std::uint16_t[nv]);
  std::uint64_t finished = 0, frontier = 0, published = 0;
  ConnModels models;
  std::uint64_t trav = 0, faces = 0, nfinal = 0, di = 0, gi = 0;
  bool glued_last = false;  // the last visit() returned a glued copy
  // Next traversal vertex: its final id, kDummy, or kNone if the stream contradicts the counts.
  auto visit = [&](bool dummy) __attribute__((always_inline)) -> std::uint32_t {
    ++trav;
    if (dummy) {
      if (di >= n_dummies) return kNone;
      ++di;
      return kDummy;
    }
    glued_last = false;
    if (gi < n_glue && dec.get(models.glue)) {
      ++gi;
      glued_last = true;
      const std::uint32_t rep = raw.get(bit_length(static_cast<std::uint32_t>(nfinal)));
      return rep < nfinal ? rep : kNone;
    }
    if (nfinal >= mesh_vertices) return kNone;
    pc[nfinal] = 0, aw[nfinal] = kNone, done[nfinal] = 0, occ_store[nfinal] = 0;
    return static_cast<std::uint32_t>(nfinal++);
  };
  // Appends triangle (a, b, c) if real and within the header's count; returns its first corner or kNone.
  auto emit = [&](std::uint32_t a, std::uint32_t b, std::uint32_t c) __attribute__((always_inline)) -> std::uint32_t {
    ++faces;
    if ((a == kDummy) | (b == kDummy) | (c == kDummy)) {  // one branch, not three
      for (const std::uint32_t x : {a, b, c})
        if (x != kDummy) ++done[x];
      return kNone;
    }
    if (nreal >= real_faces) {
      too_many = true;
      return kNone;
    }
    ++done[a], ++done[b], ++done[c];
    const std::uint32_t c0 = static_cast<std::uint32_t>(3 * nreal++);
    cw[c0] = VertexId(a), cw[c0 + 1] = VertexId(b), cw[c0 + 2] = VertexId(c);
    return c0;
  };
  // Face t = (v0, v1, v2) (its first corner) meets an older face across the edge opposite its corner k; `old` is
  // the older face's corner opposite that edge. The parallelogram goes to the later tip if it is the latest of the
  // four vertices.
  auto link = [&](std::uint32_t old, std::uint32_t t, int k, std::uint32_t v0, std::uint32_t v1, std::uint32_t v2)
      __attribute__((always_inline)) {
    if (old == kNone || t == kNone) return;
    const std::uint32_t vt[3] = {v0, v1, v2};
    const std::uint32_t vo = cw[old].value, vn = vt[k];
    const std::uint32_t x = vt[k == 2 ? 0 : k + 1], y = vt[k == 0 ? 2 : k - 1];
    const bool old_tip = vo > vn;
    const std::uint32_t tip = old_tip ? vo : vn, o = old_tip ? vn : vo;
    // One branch for the five tests (tip is a real vertex, so pc[tip] is readable). The record is o's corner:
    // in the new face if the old face's tip is the later one, else the old face's.
    if ((x < tip) & (y < tip) & (o < tip) & (pc[tip] < kMaxPg) & (tip >= frontier))
      pw[kMaxPg * static_cast<std::size_t>(tip) + pc[tip]++] = old_tip ? t + static_cast<std::uint32_t>(k) : old;
  };
  auto corner = [](std::uint32_t c0, std::uint32_t k) { return c0 == kNone ? kNone : c0 + k; };
  auto bad_vertex = [] { return corrupt("connectivity", "vertex stream disagrees with its counts"); };

  Pool pool;
  pool.occ = occ_store.get();
  pool.nodes.reserve(1024);
  std::vector<std::pair<std::uint32_t, std::uint64_t>> stack;  // (gate node, loop size)
  while (nreal < real_faces) {
    if (trav + 3 > trav_vertices || faces >= max_faces) return corrupt("connectivity", "too many components");
    const std::uint64_t nf0 = nfinal;
    const std::uint32_t v0 = visit(false), v1 = visit(false), v2 = visit(false);  // a seed face is a real face
    if (v0 == kNone || v1 == kNone || v2 == kNone) return bad_vertex();
    const std::uint32_t f0 = emit(v0, v1, v2);
    // New seed vertices (ids from nf0 on; a glued copy's representative is older) lean on the previous one.
    if (v1 >= nf0) aw[v1] = v0;
    if (v2 >= nf0) aw[v2] = v1;
    // Seed loop v0 -> v1 -> v2: the corner opposite edge v0->v1 is v2's, and so on.
    const std::uint32_t n0 = pool.make(v0, corner(f0, 2)), n1 = pool.make(v1, corner(f0, 0)),
                        n2 = pool.make(v2, corner(f0, 1));
    pool.nodes[n0].next = n1, pool.nodes[n1].next = n2, pool.nodes[n2].next = n0;
    pool.nodes[n0].prev = n2, pool.nodes[n1].prev = n0, pool.nodes[n2].prev = n1;
    std::uint32_t gate = n0;
    // The next symbol's context, computed as each case ends from the vertices it already holds (not from the
    // gate's nodes at the top of the loop: that would put two dependent loads between consecutive symbols).
    std::uint32_t ctx = ConnModels::sym_context(kC, v0, v1, done);
    std::uint64_t size = 3;
    stack.clear();
    for (;;) {
      const std::uint32_t n = gate, m = pool.nodes[n].next, p = pool.nodes[n].prev;
      const std::uint32_t s = dec.get(models.sym[ctx]);  // < 6 by the model; overrun checked every 64 faces
      const std::uint32_t a = pool.nodes[n].vtx, b = pool.nodes[m].vtx;
      // T = (b, a, x): corner 0 = b (opposite edge a->x), 1 = a (opposite x->b), 2 = x (opposite the gate).
      switch (s) {
        case kC: {
          if (trav >= trav_vertices) return corrupt("connectivity", "more vertices than announced");
          const bool hole = di < n_dummies && a != kDummy && b != kDummy && dec.get(models.hole);
          const std::uint32_t v = visit(hole);
          if (v == kNone) return bad_vertex();
          const std::uint32_t t = emit(b, a, v);
          if (v + 1 == nfinal && !glued_last) {
            // A new vertex: the newest of the four, no slot used yet, above the frontier, so link()'s tests all
            // hold and the parallelogram across the gate is its first (the most frequent record, written here).
            aw[v] = a != kDummy ? a : b != kDummy ? b : kNone;
            const std::uint32_t old = pool.nodes[n].oc;
            if (t != kNone && old != kNone) {
              pw[kMaxPg * static_cast<std::size_t>(v)] = old;
              pc[v] = 1;
            }
          } else {
            link(pool.nodes[n].oc, t, 2, b, a, v);
          }
          const std::uint32_t w = pool.make(v, corner(t, 1));
          pool.nodes[n].oc = corner(t, 0);
          pool.nodes[n].next = w, pool.nodes[w].prev = n, pool.nodes[w].next = m, pool.nodes[m].prev = w;
          ++size;
          gate = w;
          ctx = ConnModels::sym_context(kC, v, b, done);
          break;
        }
        case kL: {
          if (size < 3) return corrupt("connectivity", "L on a loop of two");
          const std::uint32_t t = emit(b, a, pool.nodes[p].vtx);
          link(pool.nodes[n].oc, t, 2, b, a, pool.nodes[p].vtx);
          link(pool.nodes[p].oc, t, 0, b, a, pool.nodes[p].vtx);
          pool.nodes[p].oc = corner(t, 1);
          pool.nodes[p].next = m, pool.nodes[m].prev = p;
          pool.release(n);
          --size;
          gate = p;
          ctx = ConnModels::sym_context(kL, pool.nodes[p].vtx, b, done);
          break;
        }
        case kR: {
          if (size < 3) return corrupt("connectivity", "R on a loop of two");
          const std::uint32_t mm = pool.nodes[m].next;
          const std::uint32_t mm_v = pool.nodes[mm].vtx;
          const std::uint32_t t = emit(b, a, mm_v);
          link(pool.nodes[n].oc, t, 2, b, a, mm_v);
          link(pool.nodes[m].oc, t, 1, b, a, mm_v);
          pool.nodes[n].oc = corner(t, 0);
          pool.nodes[n].next = mm, pool.nodes[mm].prev = n;
          pool.release(m);
          --size;
          gate = n;
          ctx = ConnModels::sym_context(kR, a, mm_v, done);
          break;
        }
        case kE: {
          if (size != 3) return corrupt("connectivity", "E on a loop that is not a triangle");
          const std::uint32_t t = emit(b, a, pool.nodes[p].vtx);
          link(pool.nodes[n].oc, t, 2, b, a, pool.nodes[p].vtx);
          link(pool.nodes[p].oc, t, 0, b, a, pool.nodes[p].vtx);
          link(pool.nodes[m].oc, t, 1, b, a, pool.nodes[p].vtx);
          pool.release(n), pool.release(m), pool.release(p);
          size = 0;
          break;
        }
        default: {  // S or M
          std::uint32_t w;
          std::uint64_t new_size, pushed_size = 0;
          bool swap_loops = false;
          if (s == kS) {
            if (size < 4) return corrupt("connectivity", "split on a loop of three or fewer");
            const std::uint32_t dir = dec.get(models.dir);
            const std::uint64_t j = get_uint(dec, raw, models.offset[ConnModels::size_class(size)]);
            if (dec.overrun()) return truncated("connectivity");
            // w: j + 1 nodes after b (before a), at most size - 2 away.
            const std::uint64_t k = j + 1;
            if (k > size - 2) return corrupt("connectivity", "split offset outside the loop");
            w = dir ? p : pool.nodes[m].next;
            for (std::uint64_t i = 1; i < k; ++i) w = dir ? pool.nodes[w].prev : pool.nodes[w].next;
            // After the splice: B = {w2, m .. prev(w)}, A = {n, w .. p}.
            const std::uint64_t size_b = dir ? size - k : k + 1, size_a = size + 1 - size_b;
            swap_loops = size_b > size_a;
            new_size = swap_loops ? size_a : size_b;
            pushed_size = swap_loops ? size_b : size_a;
          } else {
            if (stack.empty()) return corrupt("connectivity", "merge with a loop that does not exist");
            const std::uint64_t j = get_uint(dec, raw, models.stack_index);
            const std::uint32_t dir = dec.get(models.dir);
            if (dec.overrun()) return truncated("connectivity");
            if (j >= stack.size()) return corrupt("connectivity", "merge with a loop that does not exist");
            const std::size_t idx = stack.size() - 1 - static_cast<std::size_t>(j);
            const std::uint32_t g = stack[idx].first;
            const std::uint64_t s2 = stack[idx].second;
            const std::uint64_t jw = get_uint(dec, raw, models.offset[ConnModels::size_class(s2)]);
            if (dec.overrun()) return truncated("connectivity");
            // w: jw nodes from g forward, or jw + 1 nodes back from g; fewer than s2 away.
            const std::uint64_t k = dir ? jw + 1 : jw;
            if (k >= s2) return corrupt("connectivity", "merge offset outside the loop");
            w = g;
            for (std::uint64_t i = 0; i < k; ++i) w = dir ? pool.nodes[w].prev : pool.nodes[w].next;
            stack.erase(stack.begin() + static_cast<std::ptrdiff_t>(idx));
            new_size = size + s2 + 1;
          }
          const std::uint32_t v = pool.nodes[w].vtx;
          const std::uint32_t t = emit(b, a, v);
          link(pool.nodes[n].oc, t, 2, b, a, v);
          const std::uint32_t w2 = pool.make(v, corner(t, 1));
          pool.nodes[n].oc = corner(t, 0);
          const std::uint32_t pw = pool.nodes[w].prev;
          pool.nodes[n].next = w, pool.nodes[w].prev = n, pool.nodes[pw].next = w2, pool.nodes[w2].prev = pw;
          pool.nodes[w2].next = m, pool.nodes[m].prev = w2;
          size = new_size;
          gate = w2;
          if (s == kS) {
            stack.emplace_back(swap_loops ? w2 : n, pushed_size);
            if (swap_loops) gate = n;
          }
          ctx = ConnModels::sym_context(s, pool.nodes[gate].vtx, pool.nodes[pool.nodes[gate].next].vtx, done);
          break;
        }
      }
      if (s == kE) {
        if (stack.empty()) break;
        gate = stack.back().first;
        size = stack.back().second;
        stack.pop_back();
        ctx = ConnModels::sym_context(kE, pool.nodes[gate].vtx, pool.nodes[pool.nodes[gate].next].vtx, done);
      }
      // Every 64 faces (both sides do the same): the frontier, the published frontier, a read past the end, too
      // many faces (the last faces of a piece may be a hole's dummy faces: only exceeding the header's count is an
      // error; an extra face is never stored, and 128 of them at most are decoded before this stops).
      if ((faces & 63) == 0) {
        if (faces >= max_faces || too_many) return corrupt("connectivity", "more faces than the header announces");
        while (finished < nfinal && occ_store[finished] == 0) ++finished;
        frontier = std::max(finished, nfinal > kSlotWindow ? nfinal - kSlotWindow : 0);
        if (pipe && frontier >= published + kPublishStep) {
          pipe->frontier->store(frontier, std::memory_order_release);
          published = frontier;
        }
        if (dec.overrun()) return truncated("connectivity");
      }
    }
  }
  for (std::uint64_t i = nfinal; i < limits.num_vertices; ++i) pc[i] = 0, aw[i] = kNone;  // isolated
  if (too_many) return corrupt("connectivity", "more faces than the header announces");
  if (trav != trav_vertices || di != n_dummies || gi != n_glue || nfinal != mesh_vertices)
    return corrupt("connectivity", "decoded counts differ from the stream's counts");
  out.manifold_faces = nreal;
  if (out.manifold_faces != real_faces)
    return corrupt("connectivity", fmt::format("{} faces decoded, header says {}", out.manifold_faces + n_degenerate,
                                               limits.num_faces));
  const int id_bits = bit_length(static_cast<std::uint32_t>(limits.num_vertices ? limits.num_vertices - 1 : 0));
  for (std::uint64_t i = 0; i < n_degenerate; ++i) {
    std::uint32_t id[3];
    for (auto& x : id) x = raw.get(id_bits);
    if (raw.overrun()) return truncated("connectivity");
    for (auto x : id)
      if (x >= limits.num_vertices) return corrupt("connectivity", "degenerate face references a missing vertex");
    for (int k = 0; k < 3; ++k) cw[3 * (nreal + i) + k] = VertexId(id[k]);
  }
  if (dec.overrun() || raw.overrun()) return truncated("connectivity");
  return {};
}
}  // namespace

Status decode_connectivity(std::span<const std::uint8_t> bytes, const Limits& limits, Connectivity& out,
                           const Pipeline* pipe) {
  Status r = decode_connectivity_impl(bytes, limits, pipe, out);
  if (pipe && pipe->frontier)
    pipe->frontier->store(r.ok() ? limits.num_vertices : kAborted, std::memory_order_release);
  return r;
}

// The core this thread runs on, -1 where that is not known.
inline int current_cpu() {
#if defined(__linux__)
  return sched_getcpu();
#else
  return -1;
#endif
}

// Moves the calling thread off core `cpu` if its affinity allows another one, leaving its affinity as it was;
// true if it then runs elsewhere.
inline bool move_off(int cpu) {
#if defined(__linux__)
  cpu_set_t mask, other;
  if (cpu < 0 || cpu >= CPU_SETSIZE || sched_getaffinity(0, sizeof mask, &mask) != 0) return false;
  other = mask;
  CPU_CLR(cpu, &other);
  if (CPU_COUNT(&other) == 0 || sched_setaffinity(0, sizeof other, &other) != 0) return false;
  sched_setaffinity(0, sizeof mask, &mask);
  return current_cpu() != cpu;
#else
  (void)cpu;
  return false;
#endif
}

// Spin-then-yield wait for `ready`.
template <class Ready>
void spin_until(Ready ready) {
  for (int spins = 0; !ready(); ++spins) spin_wait_step(spins);
}

// A Decoder's geometry thread. After each job (and when it starts) it polls for the next one for kSpinWindow, then
// parks on `work` until a job is posted or the Decoder is destroyed. It takes the job, runs it if it claims it
// before the decoding thread does, and reports it done. Placement, measured on the loaded 2-core VM (other jobs
// at nice 10 on both cores; `tessera decode --repeat 40`, best): a parked thread woken by the decoding thread
// is put by the kernel on its waker's core (the job taken within ~10 us, but on that core in 9 of 10 bunny
// decodes: 3.0 ms, the one-thread time, where a fresh thread took 2.1 ms), and once there it stays there (woken
// again, its previous core and its waker's are the same one). So a worker that finds itself on the decoding
// thread's core moves off it once (an affinity mask without that core, then its own mask back, so later wake-ups
// start from the other core); if it cannot, it leaves the job to the decoding thread. fandisk 0.40 -> 0.24 ms,
// cheese 0.75 -> 0.51 ms against a fresh call (which does not pipeline them); leaving co-located jobs without the
// move: 0.40 -> 0.40 / 0.75 -> 0.72 ms. Polling 500 us against parking at once: fandisk 0.24 against 0.31-0.37 ms.
struct Decoder::Worker {
  static constexpr auto kSpinWindow = std::chrono::microseconds(500);
  struct Job {
    PgView view;
    std::span<const std::uint8_t> geometry;
    int bits = 0;
    std::span<Vec3f> pos;
    std::atomic<std::uint64_t>* frontier = nullptr;
    std::atomic<bool>* claimed = nullptr;
    Status* status = nullptr;
    int cpu = -1;  // the decoding thread's core when it posted the job (-1: unknown)
    std::atomic<bool> done{false};
  };
  std::mutex mu;
  std::condition_variable work;
  Job* job = nullptr;                // posted, not yet taken (under mu)
  bool stop = false;                 // under mu
  std::atomic<bool> pending{false};  // job != nullptr || stop, for the polling
  std::thread thread;

  void post(Job* j) {
    j->cpu = current_cpu();
    {
      std::lock_guard lk(mu);
      job = j;
      pending.store(true, std::memory_order_release);
    }
    work.notify_one();
  }
  // True if `j` was still waiting (it is withdrawn: the worker will not see it).
  bool withdraw(Job* j) {
    std::lock_guard lk(mu);
    if (job != j) return false;
    job = nullptr;
    pending.store(stop, std::memory_order_relaxed);
    return true;
  }
  void run() {
    for (;;) {
      const auto until = std::chrono::steady_clock::now() + kSpinWindow;
      for (unsigned i = 1; !pending.load(std::memory_order_acquire); ++i) {
        cpu_pause();
        if (i % 256 == 0 && std::chrono::steady_clock::now() > until) break;
      }
      Job* j;
      {
        std::unique_lock lk(mu);
        work.wait(lk, [this] { return stop || job != nullptr; });
        if (stop) return;
        j = job;
        job = nullptr;
        pending.store(false, std::memory_order_relaxed);
      }
      // On the decoding thread's own core the two passes would take turns on it: move off it once (an affinity
      // mask without that core, then the caller's mask back, so the thread stays where it lands), else leave the
      // job to the decoding thread.
      bool apart = j->cpu < 0 || current_cpu() != j->cpu;
      if (!apart) apart = move_off(j->cpu);
      if (apart && !j->claimed->exchange(true, std::memory_order_acq_rel))
        *j->status = decode_positions(j->view, j->geometry, j->bits, j->pos, j->frontier);
      j->done.store(true, std::memory_order_release);  // the last touch of *j
    }
  }
  ~Worker() {
    {
      std::lock_guard lk(mu);
      stop = true;
      pending.store(true, std::memory_order_release);
    }
    work.notify_one();
    if (thread.joinable()) thread.join();
  }
};

namespace {
// worker == nullptr: a thread of its own for this decode (decode()); else the Decoder's parked thread.
Result<Mesh> decode_impl(std::span<const std::uint8_t> connectivity, std::span<const std::uint8_t> geometry,
                         const Quantizer& quant, const Limits& limits, unsigned threads, std::uint64_t min_vertices,
                         Decoder::Worker* worker) {
  const std::size_t n = static_cast<std::size_t>(limits.num_vertices);
  // Three symbols of a model with at least 16 active symbols per vertex.
  if (n > justified(geometry.size(), 16) / 3 + 1) return corrupt("geometry", "too short for the announced vertex count");
  // The codes are decoded into the output's position array (int32 bit patterns in the float slots) and
  // dequantized in place: no second position array at the decoder's peak.
  Mesh mesh;
  auto& pos = mesh.mutable_positions();
  // Owned here, so that the per-vertex arrays outlive a geometry thread still reading them when the connectivity
  // pass fails (it is joined, or its job reported done, before this goes out of scope).
  Connectivity conn_store;
  Connectivity* const c = &conn_store;
  const unsigned hw = std::max(1u, std::thread::hardware_concurrency());
  if ((threads == 0 ? hw : threads) > 1 && n >= min_vertices) {
    // Pipelined: the geometry pass runs on a second thread, vertex by vertex behind the connectivity pass's
    // frontier (on the bunny it trails the newest vertex by ~2 %).
    pos.resize(n);
    std::atomic<std::uint64_t> frontier{0};
    // Whoever claims the geometry pass first runs it: the worker as soon as it runs, or this thread once the
    // connectivity pass is done if the worker has not started by then (a new thread may take longer to be
    // scheduled than a small mesh's whole connectivity pass; the result is the same either way).
    std::atomic<bool> claimed{false};
    Status gstatus;
    std::thread own;
    Decoder::Worker::Job job;
    bool posted = false;
    Pipeline pipe;
    pipe.frontier = &frontier;
    pipe.started = [&](const Connectivity& conn) {
      if (worker) {
        if (!worker->thread.joinable()) {
          try {
            worker->thread = std::thread([worker] { worker->run(); });
          } catch (...) {  // no thread: decode the geometry after the connectivity below
            return;
          }
        }
        job.view = view(conn), job.geometry = geometry, job.bits = quant.bits, job.pos = pos;
        job.frontier = &frontier, job.claimed = &claimed, job.status = &gstatus;
        worker->post(&job);
        posted = true;
        return;
      }
      try {
        own = std::thread([&gstatus, &frontier, &claimed, &pos, geometry, bits = quant.bits, v = view(conn)] {
          if (claimed.exchange(true, std::memory_order_acq_rel)) return;
          gstatus = decode_positions(v, geometry, bits, pos, &frontier);
        });
      } catch (...) {  // no thread: decode the geometry after the connectivity below
      }
    };
    Status cs = decode_connectivity(connectivity, limits, conn_store, &pipe);
    // A job the parked thread has not taken yet is withdrawn (this thread runs it, no wait for a late wake-up).
    const bool withdrawn = posted && worker->withdraw(&job);
    const bool mine = withdrawn || !claimed.exchange(true, std::memory_order_acq_rel);
    if (cs.ok() && mine) gstatus = decode_positions(view(*c), geometry, quant.bits, pos);
    if (own.joinable()) own.join();
    if (posted && !withdrawn) spin_until([&job] { return job.done.load(std::memory_order_acquire); });
    if (!cs.ok()) return cs.take_error();
    if (!gstatus.ok()) return gstatus.take_error();
  } else {
    TESSERA_TRY(decode_connectivity(connectivity, limits, conn_store));
    pos.resize(n);
    TESSERA_TRY(decode_positions(view(*c), geometry, quant.bits, pos));
  }
  c->pg.reset(), c->pg_count.reset(), c->anchor.reset();
  const double step = quant.step();
  const double o[3] = {quant.origin[0], quant.origin[1], quant.origin[2]};
  for (std::size_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k)
      pos[i][k] = static_cast<float>(o[k] + static_cast<double>(std::bit_cast<std::int32_t>(pos[i][k])) * step);
  mesh.assign_triangles(std::move(c->corners));
  return mesh;
}
}  // namespace

Result<Mesh> decode(std::span<const std::uint8_t> connectivity, std::span<const std::uint8_t> geometry,
                    const Quantizer& quant, const Limits& limits, unsigned threads) {
  return decode_impl(connectivity, geometry, quant, limits, threads, kPipelineMinVertices, nullptr);
}

Decoder::Decoder(std::uint64_t pipeline_min_vertices)
    : worker_(std::make_unique<Worker>()), min_vertices_(pipeline_min_vertices) {}
Decoder::~Decoder() = default;
Result<Mesh> Decoder::decode(std::span<const std::uint8_t> connectivity, std::span<const std::uint8_t> geometry,
                             const Quantizer& quant, const Limits& limits, unsigned threads) {
  return decode_impl(connectivity, geometry, quant, limits, threads, min_vertices_, worker_.get());
}

}  // namespace tessera::codec::fast
