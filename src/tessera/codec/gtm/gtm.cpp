// Deering's generalized triangle mesh: building the vertex-command stream, replaying it, and range-coding it.
//
// Follows M. Deering, "Geometry Compression" (SIGGRAPH 1995): a generalized triangle strip (restart / replace
// oldest / replace middle) plus a 16-entry FIFO mesh buffer that vertices enter when their push bit is set and
// that later commands reference by a 4-bit depth. Deering specifies the format, not how to find a good command
// stream; ours: (1) the triangle order is strips::stripify with each strip started next to the first triangle of
// the previous one, so strips run side by side; (2) the encoder knows the future, so it pushes a vertex only when
// it is used again within a short window of commands, and re-pushes a buffered vertex that is about to fall out;
// (3) a vertex that is not in the buffer (Deering re-sends it, duplicating its coordinates) is named instead by its
// position among the already decoded neighbours of the two register vertices the new triangle keeps (the
// "adjacency reference": the previous strip has usually drawn that edge already), or failing that by a global
// back-reference in first-use numbers, which keeps connectivity lossless; an adjacency reference among the first
// four neighbours is also preferred to a buffer reference, being cheaper to code; (4) the two restart codes
// (Deering's restart clockwise / counter-clockwise) pick, among the six register orders of a strip's first
// triangle, the one whose continuation needs the fewest replace-middle codes; (5) every field is coded with
// adaptive binary contexts (code after code, reference kind and push bit by command position) instead of Deering's
// fixed-width fields.
#include "tessera/codec/gtm/gtm.h"

#include <algorithm>
#include <cassert>
#include <memory>

#include <fmt/format.h>

#include "tessera/codec/strips/strip_registers.h"
#include "tessera/codec/strips/stripify.h"
#include "tessera/entropy/bytes.h"
#include "tessera/entropy/range_coder.h"

namespace tessera::gtm {
namespace {

using strips::detail::kNone;
using strips::detail::Regs;
using strips::detail::Tri;
using strips::detail::remaining;
using strips::detail::same_oriented;

// Continuation of `r` drawing t: 2 = replace oldest, 3 = replace middle, 0 = none.
int continuation(const Regs& r, const Tri& t, std::uint32_t& d) {
  if (r.a == kNone) return 0;
  d = remaining(t, r.b, r.c);
  if (d != kNone && same_oriented(r.replace_oldest(d).tri(), t)) return 2;
  d = remaining(t, r.a, r.c);
  if (d != kNone && same_oriented(r.replace_middle(d).tri(), t)) return 3;
  return 0;
}

// The mesh buffer: FIFO of the last kBufferSize pushed vertex numbers.
struct MeshBuffer {
  std::uint32_t slot[kBufferSize] = {};
  int top = 0, count = 0;
  void push(std::uint32_t v) {
    top = (top + 1) % kBufferSize;
    slot[top] = v;
    if (count < kBufferSize) ++count;
  }
  std::uint32_t at(int depth) const { return slot[(top - depth + kBufferSize) % kBufferSize]; }
  int find(std::uint32_t v) const {
    for (int d = 0; d < count; ++d)
      if (at(d) == v) return d;
    return -1;
  }
};

// Replays commands (decoder side); resolves each command's vertex number from its reference.
class Machine {
 public:
  explicit Machine(std::uint64_t max_vertices) : max_vertices_(max_vertices) {}
  Status apply(Command& cmd, std::vector<Tri>& out) {
    std::uint32_t v;
    switch (cmd.ref) {
      case Ref::kNew:
        if (next_new_ >= max_vertices_) return make_error(ErrorCode::kCorrupt, "gtm: more new vertices than declared");
        v = next_new_++;
        break;
      case Ref::kBuffer:
        if (cmd.depth >= buffer_.count)
          return make_error(ErrorCode::kCorrupt, fmt::format("gtm: mesh-buffer depth {} of {} entries", cmd.depth,
                                                             buffer_.count));
        v = buffer_.at(cmd.depth);
        break;
      case Ref::kGlobal:
        if (cmd.vertex >= next_new_) return make_error(ErrorCode::kCorrupt, "gtm: reference to an undecoded vertex");
        v = cmd.vertex;
        break;
      case Ref::kAdjacent: {
        const std::uint32_t* list = nullptr;
        const std::size_t n = candidates(cmd, list);
        if (cmd.adj >= n) return make_error(ErrorCode::kCorrupt, "gtm: adjacency reference out of range");
        v = list[cmd.adj];
        break;
      }
      default:
        return make_error(ErrorCode::kCorrupt, "gtm: bad reference kind");
    }
    cmd.vertex = v;
    if (cmd.ref == Ref::kNew) adj_.emplace_back();
    if (cmd.push) buffer_.push(v);
    if (pending_ > 0) {
      // Completing a restart.
      if (pending_ == 2) regs_.b = v;
      else {
        regs_.c = v;
        emit(out);
      }
      --pending_;
      return {};
    }
    switch (cmd.code) {
      case Code::kRestart:
      case Code::kRestartFlipped:
        regs_ = Regs{v, kNone, kNone, cmd.code == Code::kRestartFlipped};
        pending_ = 2;
        return {};
      case Code::kReplaceOldest:
      case Code::kReplaceMiddle:
        if (regs_.c == kNone) return make_error(ErrorCode::kCorrupt, "gtm: strip continuation before any restart");
        regs_ = cmd.code == Code::kReplaceOldest ? regs_.replace_oldest(v) : regs_.replace_middle(v);
        emit(out);
        return {};
    }
    return make_error(ErrorCode::kCorrupt, "gtm: bad code");
  }
  bool expects_code() const { return pending_ == 0; }
  bool in_strip() const { return regs_.c != kNone; }
  std::uint32_t decoded_vertices() const { return next_new_; }
  int buffer_count() const { return buffer_.count; }
  int buffer_find(std::uint32_t v) const { return buffer_.find(v); }

  // The adjacency-reference candidates for command `cmd` in the current state: the decoded neighbours of the
  // register vertex the new triangle keeps besides the newest one, then those of the newest one (restart: of the
  // vertices read so far, or for its first vertex of the previous strip's registers, newest first). Returns the count and points `list` at a scratch array.
  std::size_t candidates(const Command& cmd, const std::uint32_t*& list) {
    scratch_.clear();
    std::uint32_t keep[3] = {kNone, kNone, kNone};
    if (pending_ == 0 && (cmd.code == Code::kRestart || cmd.code == Code::kRestartFlipped)) {
      // A restart's first vertex: around the end of the previous strip.
      keep[0] = regs_.c;
      keep[1] = regs_.b;
      keep[2] = regs_.a;
    } else if (pending_ == 2) {
      keep[0] = regs_.a;
    } else if (pending_ == 1) {
      keep[0] = regs_.b;
      keep[1] = regs_.a;
    } else if (regs_.c != kNone && (cmd.code == Code::kReplaceOldest || cmd.code == Code::kReplaceMiddle)) {
      keep[0] = cmd.code == Code::kReplaceOldest ? regs_.b : regs_.a;
      keep[1] = regs_.c;
    }
    for (std::uint32_t k : keep) {
      if (k == kNone || k >= adj_.size()) continue;
      for (std::uint32_t u : adj_[k])
        if (std::find(scratch_.begin(), scratch_.end(), u) == scratch_.end()) scratch_.push_back(u);
    }
    list = scratch_.data();
    return scratch_.size();
  }

 private:
  void emit(std::vector<Tri>& out) {
    const Tri t = regs_.tri();
    out.push_back(t);
    for (int i = 0; i < 3; ++i) link(t[i], t[(i + 1) % 3]);
  }
  void link(std::uint32_t p, std::uint32_t q) {
    if (p == q) return;
    auto& lp = adj_[p];
    if (std::find(lp.begin(), lp.end(), q) != lp.end()) return;
    lp.push_back(q);
    adj_[q].push_back(p);
  }
  std::vector<std::vector<std::uint32_t>> adj_;  // decoded neighbours of each decoded vertex, in decoding order
  std::vector<std::uint32_t> scratch_;

  std::uint64_t max_vertices_;
  std::uint32_t next_new_ = 0;
  MeshBuffer buffer_;
  Regs regs_;
  int pending_ = 0;
};

// Scores a restart's register order by how the next triangles continue from it.
int lookahead_score(Regs r, std::span<const Tri> next) {
  int score = 0;
  for (const Tri& t : next) {
    std::uint32_t d;
    const int k = continuation(r, t, d);
    if (!k) break;
    score += k == 2 ? 3 : 2;
    r = k == 2 ? r.replace_oldest(d) : r.replace_middle(d);
  }
  return score;
}

// Coding contexts: command position class (restart vertex 0/1/2, replace oldest, replace middle).
int position_class(const Command& c, int pending_before) {
  if (pending_before == 2) return 1;
  if (pending_before == 1) return 2;
  if (c.code == Code::kReplaceOldest) return 3;
  if (c.code == Code::kReplaceMiddle) return 4;
  return 0;
}

struct Models {
  entropy::SymbolModel<2> code[5];
  entropy::BitModel is_new[5][2], is_buffer[5], is_adjacent[5];
  entropy::SymbolModel<4> depth[5];
  entropy::UIntModel<16> adjacent[5];
  entropy::UIntModel<32> global;
  entropy::BitModel push[4][5][2];
};

}  // namespace

Result<GtmProgram> build_gtm(const Mesh& mesh, const GtmOptions& options) {
  TESSERA_TRY(mesh.validate());
  if (!mesh.all_triangles()) return make_error(ErrorCode::kUnsupported, "gtm encodes triangle meshes only");
  strips::StripifyOptions so;
  so.max_strip_triangles = options.strip_triangles;
  so.follow_previous = true;
  so.grow_backward = false;
  auto st = strips::stripify(mesh, so);
  if (!st.ok()) return st.take_error();
  // Triangle sequence: strips in order, then the degenerate faces.
  std::vector<Tri> tris;
  tris.reserve(mesh.num_faces());
  for (std::size_t s = 0; s < st->num_strips(); ++s) {
    const auto t = strips::expand_strip_indices(st->strip(s), false);
    tris.insert(tris.end(), t.begin(), t.end());
  }
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    const auto t = mesh.triangle(FaceId(static_cast<std::uint32_t>(f)));
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) tris.push_back({t[0].value, t[1].value, t[2].value});
  }
  assert(tris.size() == mesh.num_faces());

  // Pass 1: codes and input vertices.
  GtmProgram prog;
  prog.triangles = tris.size();
  std::vector<std::uint32_t> cmd_vertex;  // input vertex of each command
  prog.commands.reserve(tris.size() + tris.size() / 4);
  cmd_vertex.reserve(tris.size() + tris.size() / 4);
  Regs regs;
  for (std::size_t i = 0; i < tris.size(); ++i) {
    const Tri& t = tris[i];
    std::uint32_t d;
    const int k = continuation(regs, t, d);
    if (k) {
      Command c;
      c.code = k == 2 ? Code::kReplaceOldest : Code::kReplaceMiddle;
      prog.commands.push_back(c);
      cmd_vertex.push_back(d);
      regs = k == 2 ? regs.replace_oldest(d) : regs.replace_middle(d);
      continue;
    }
    // Restart: the register order (and winding code) that the following triangles continue best from.
    const std::span<const Tri> next(tris.data() + i + 1, std::min<std::size_t>(3, tris.size() - i - 1));
    Regs best{t[0], t[1], t[2], false};
    int best_score = -1;
    for (int flip = 0; flip < 2; ++flip) {
      for (int r = 0; r < 3; ++r) {
        const std::uint32_t x = t[r], y = t[(r + 1) % 3], z = t[(r + 2) % 3];
        const Regs cand = flip ? Regs{y, x, z, true} : Regs{x, y, z, false};
        assert(same_oriented(cand.tri(), t));
        const int sc = lookahead_score(cand, next);
        if (sc > best_score) {
          best_score = sc;
          best = cand;
        }
      }
    }
    regs = best;
    Command c0;
    c0.code = best.flip ? Code::kRestartFlipped : Code::kRestart;
    prog.commands.push_back(c0);
    prog.commands.push_back(Command{});
    prog.commands.push_back(Command{});
    cmd_vertex.insert(cmd_vertex.end(), {best.a, best.b, best.c});
  }

  // Pass 2: references and push bits, knowing each vertex's next use.
  const std::size_t n = prog.commands.size();
  std::vector<std::uint32_t> next_use(n, kNone), last(mesh.num_vertices(), kNone);
  for (std::size_t i = n; i-- > 0;) {
    next_use[i] = last[cmd_vertex[i]];
    last[cmd_vertex[i]] = static_cast<std::uint32_t>(i);
  }
  std::vector<std::uint32_t> number(mesh.num_vertices(), kNone);
  Machine sim(~std::uint64_t{0});  // the decoder's state, to pick references it can resolve
  std::vector<Tri> drawn;
  drawn.reserve(tris.size());
  for (std::size_t i = 0; i < n; ++i) {
    Command& c = prog.commands[i];
    const std::uint32_t v = cmd_vertex[i];
    int depth = -1;
    if (number[v] == kNone) {
      number[v] = static_cast<std::uint32_t>(prog.vertex_order.size());
      prog.vertex_order.push_back(v);
      c.ref = Ref::kNew;
    } else {
      // A buffer reference unless the vertex is among the first few decoded neighbours (cheaper to name).
      depth = sim.buffer_find(number[v]);
      const std::uint32_t* list = nullptr;
      const std::size_t m = sim.candidates(c, list);
      const std::size_t hit = static_cast<std::size_t>(std::find(list, list + m, number[v]) - list);
      if (hit < m && (depth < 0 || hit < options.adjacent_first)) {
        c.ref = Ref::kAdjacent;
        c.adj = static_cast<std::uint32_t>(hit);
      } else if (depth >= 0) {
        c.ref = Ref::kBuffer;
        c.depth = static_cast<std::uint8_t>(depth);
      } else {
        c.ref = Ref::kGlobal;
      }
    }
    c.vertex = number[v];
    const bool soon = next_use[i] != kNone && next_use[i] - i <= options.push_window;
    c.push = soon && (depth < 0 || depth >= static_cast<int>(options.refresh_depth));
    Command applied = c;
    [[maybe_unused]] const Status st_apply = sim.apply(applied, drawn);
    assert(st_apply.ok() && applied.vertex == number[v]);
  }
  return prog;
}

Result<std::vector<std::array<std::uint32_t, 3>>> run_gtm(std::span<const Command> commands) {
  Machine m(~std::uint64_t{0});
  std::vector<Tri> out;
  for (Command c : commands) {
    if (!m.expects_code() && c.code != Code::kReplaceOldest)
      return make_error(ErrorCode::kCorrupt, "gtm: restart needs two more vertices");
    TESSERA_TRY(m.apply(c, out));
  }
  if (!m.expects_code()) return make_error(ErrorCode::kCorrupt, "gtm: stream ends inside a restart");
  return out;
}

GtmStats gtm_stats(const GtmProgram& p) {
  GtmStats s;
  s.triangles = p.triangles;
  s.vertices = p.vertex_order.size();
  s.commands = p.commands.size();
  int pending = 0;
  for (const Command& c : p.commands) {
    const bool coded_code = pending == 0;
    if (coded_code) {
      if (c.code == Code::kRestart || c.code == Code::kRestartFlipped) {
        ++s.strips;
        pending = 2;
      } else if (c.code == Code::kReplaceOldest) {
        ++s.replace_oldest;
      } else {
        ++s.replace_middle;
      }
    } else {
      --pending;
    }
    s.buffer_refs += c.ref == Ref::kBuffer;
    s.global_refs += c.ref == Ref::kGlobal;
    s.adjacent_refs += c.ref == Ref::kAdjacent;
    s.pushes += c.push;
    s.deering_bits += 4 + (c.ref == Ref::kBuffer ? 4 : 0);
  }
  std::string bytes;
  write_gtm(p, bytes);
  s.coded_bits = 8 * bytes.size();
  return s;
}

std::string format_gtm(std::span<const Command> commands) {
  std::string out;
  int pending = 0;
  for (const Command& c : commands) {
    if (!out.empty()) out.push_back(' ');
    if (pending) {
      out += "RO ";
      --pending;
    } else if (c.code == Code::kRestart || c.code == Code::kRestartFlipped) {
      out += c.code == Code::kRestart ? "R " : "R' ";
      pending = 2;
    } else {
      out += c.code == Code::kReplaceOldest ? "RO " : "RM ";
    }
    if (c.ref == Ref::kBuffer) out += fmt::format("-{}", int(c.depth) + 1);
    else if (c.ref == Ref::kGlobal) out += fmt::format("G{}", c.vertex);
    else if (c.ref == Ref::kAdjacent) out += fmt::format("A{}", c.adj);
    else out += fmt::format("{}", c.vertex);
    if (c.push) out += " P";
  }
  return out;
}

void write_gtm(const GtmProgram& p, std::string& out) {
  entropy::ByteWriter w(out);
  w.varint(p.triangles);
  w.varint(p.vertex_order.size());
  std::string payload;
  {
    entropy::RangeEncoder enc(payload);
    auto m = std::make_unique<Models>();
    int pending = 0, prev_code = 4, prev_new = 0, prev_push = 0;
    std::uint32_t decoded = 0;
    for (const Command& c : p.commands) {
      const int pos = position_class(c, pending);
      if (pending == 0) {
        m->code[prev_code].encode(enc, static_cast<std::uint32_t>(c.code));
        prev_code = static_cast<int>(c.code);
        if (c.code == Code::kRestart || c.code == Code::kRestartFlipped) pending = 3;
      }
      if (pending > 0) --pending;
      enc.encode(m->is_new[pos][prev_new], c.ref == Ref::kNew);
      if (c.ref != Ref::kNew) {
        enc.encode(m->is_buffer[pos], c.ref == Ref::kBuffer);
        if (c.ref == Ref::kBuffer) {
          m->depth[pos].encode(enc, c.depth);
        } else {
          enc.encode(m->is_adjacent[pos], c.ref == Ref::kAdjacent);
          if (c.ref == Ref::kAdjacent) m->adjacent[pos].encode(enc, c.adj);
          else m->global.encode(enc, decoded - 1 - c.vertex);
        }
      } else {
        ++decoded;
      }
      prev_new = c.ref == Ref::kNew;
      enc.encode(m->push[static_cast<int>(c.ref)][pos][prev_push], c.push);
      prev_push = c.push;
    }
    enc.finish();
  }
  out += payload;
}

Result<GtmDecoded> read_gtm(std::span<const std::uint8_t> bytes, std::uint64_t max_triangles,
                            std::uint64_t max_vertices) {
  // Header: two LEB128 varints (triangles, vertices).
  entropy::ByteReader header(bytes);
  std::uint64_t nt = 0, nv = 0;
  if (!header.varint(nt) || !header.varint(nv)) return make_error(ErrorCode::kTruncated, "gtm: header ends early");
  const std::size_t pos = header.offset();
  if (nt > max_triangles)
    return make_error(ErrorCode::kCorrupt, fmt::format("gtm: {} triangles declared, at most {} allowed", nt,
                                                       max_triangles));
  if (nv > max_vertices || nv > 3 * nt)
    return make_error(ErrorCode::kCorrupt, fmt::format("gtm: {} vertices declared for {} triangles", nv, nt));
  // An adaptive binary decision costs at least ~0.002 bits here, so no honest stream draws more than a few
  // thousand triangles per byte; refusing more bounds the work and memory a forged header can cause.
  if (nt > 2048 * (bytes.size() - pos + 1))
    return make_error(ErrorCode::kCorrupt, fmt::format("gtm: {} triangles cannot fit in {} bytes", nt, bytes.size()));
  GtmDecoded out;
  entropy::RangeDecoder dec(bytes.data() + pos, bytes.size() - pos);
  auto m = std::make_unique<Models>();
  Machine mach(nv);
  int pending = 0, prev_code = 4, prev_new = 0, prev_push = 0;
  // Reserve no more than the input could plausibly describe.
  out.triangles.reserve(static_cast<std::size_t>(std::min<std::uint64_t>(nt, 64 * bytes.size() + 16)));
  while (out.triangles.size() < nt) {
    Command c;
    if (pending == 0) {
      c.code = static_cast<Code>(m->code[prev_code].decode(dec));
      prev_code = static_cast<int>(c.code);
      if (c.code == Code::kRestart || c.code == Code::kRestartFlipped) pending = 3;
    }
    const int pc = position_class(c, pending == 3 ? 0 : pending);
    if (pending > 0) --pending;
    const bool is_new = dec.decode(m->is_new[pc][prev_new]);
    if (is_new) {
      c.ref = Ref::kNew;
    } else if (dec.decode(m->is_buffer[pc])) {
      c.ref = Ref::kBuffer;
      c.depth = static_cast<std::uint8_t>(m->depth[pc].decode(dec));
    } else if (dec.decode(m->is_adjacent[pc])) {
      c.ref = Ref::kAdjacent;
      c.adj = m->adjacent[pc].decode(dec);
    } else {
      c.ref = Ref::kGlobal;
      const std::uint32_t u = m->global.decode(dec);
      if (u >= mach.decoded_vertices()) return make_error(ErrorCode::kCorrupt, "gtm: global reference out of range");
      c.vertex = mach.decoded_vertices() - 1 - u;
    }
    prev_new = is_new;
    c.push = dec.decode(m->push[static_cast<int>(c.ref)][pc][prev_push]);
    prev_push = c.push;
    if (dec.overrun()) return make_error(ErrorCode::kTruncated, "gtm: command stream ends early");
    TESSERA_TRY(mach.apply(c, out.triangles));
    out.commands.push_back(c);
  }
  if (mach.decoded_vertices() != nv)
    return make_error(ErrorCode::kCorrupt, fmt::format("gtm: {} vertices decoded, {} declared",
                                                       mach.decoded_vertices(), nv));
  out.vertices = mach.decoded_vertices();
  return out;
}

}  // namespace tessera::gtm
