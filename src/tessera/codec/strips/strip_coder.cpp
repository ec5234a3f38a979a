// Triangle-strip connectivity coder: strips::stripify's generalized strips written as the seed describes them.
//
// Seed 000 (slide 40) codes a strip mesh as "number and lengths of the strips, two vertex references per strip,
// one vertex reference per triangle"; seed 003 adds "a vertex and a bit per triangle" for the strip direction.
// We code exactly that: per strip its length, three references for its first triangle, then per triangle one
// adaptive swap bit (replace oldest = the plain strip step, replace middle = a swap, as in Deering's generalized
// strips) and one reference. Departures: references are not raw indices but an adaptive choice of new vertex
// (implicit number) / position in a 32-entry move-to-front cache of recently referenced vertices / first-use
// distance, and every field is range coded with context models (tessera::entropy).
// The strip registers are shared with gtm.cpp (strip_registers.h).
#include "tessera/codec/strips/strip_coder.h"

#include <algorithm>
#include <cassert>
#include <memory>

#include <fmt/format.h>

#include "tessera/codec/strips/strip_registers.h"
#include "tessera/codec/strips/stripify.h"
#include "tessera/entropy/bytes.h"
#include "tessera/entropy/range_coder.h"

namespace tessera::strips {
namespace {

using detail::kNone;
using detail::Regs;
using detail::Tri;
using detail::remaining;
using detail::same_oriented;
constexpr int kCacheSize = 32;

// 1 = plain step, 2 = swap, 0 = t does not continue r.
int continuation(const Regs& r, const Tri& t, std::uint32_t& d) {
  d = remaining(t, r.b, r.c);
  if (d != kNone && same_oriented(r.step(false, d).tri(), t)) return 1;
  d = remaining(t, r.a, r.c);
  if (d != kNone && same_oriented(r.step(true, d).tri(), t)) return 2;
  return 0;
}

// Move-to-front cache of vertex numbers.
struct Cache {
  std::uint32_t slot[kCacheSize] = {};
  int count = 0;
  int find(std::uint32_t v) const {
    for (int i = 0; i < count; ++i)
      if (slot[i] == v) return i;
    return -1;
  }
  void touch(std::uint32_t v) {
    int i = find(v);
    if (i < 0) i = count < kCacheSize ? count++ : kCacheSize - 1;
    for (; i > 0; --i) slot[i] = slot[i - 1];
    slot[0] = v;
  }
};

struct Models {
  entropy::UIntModel<32> length;
  entropy::BitModel is_new[4][2], is_cached[4];
  entropy::SymbolModel<5> cache_pos[4];
  entropy::UIntModel<32> global;
  entropy::BitModel swap[2];
};

struct Run {
  Regs start;
  std::vector<std::pair<bool, std::uint32_t>> steps;  // (swap, new vertex), input ids
};

}  // namespace

Result<std::string> encode_strip_connectivity(const Mesh& mesh, std::vector<std::uint32_t>& vertex_order,
                                              StripCoderStats* stats) {
  TESSERA_TRY(mesh.validate());
  if (!mesh.all_triangles()) return make_error(ErrorCode::kUnsupported, "strips encode triangle meshes only");
  auto st = stripify(mesh);
  if (!st.ok()) return st.take_error();

  // Runs: each stripify strip, split wherever a triangle does not continue the registers (never, in practice).
  std::vector<Run> runs;
  auto add_strip = [&](const std::vector<Tri>& tris) {
    std::size_t i = 0;
    while (i < tris.size()) {
      Run run;
      const Tri& t = tris[i];
      run.start = Regs{t[0], t[1], t[2], false};
      if (i + 1 < tris.size()) {
        int best = 0;
        for (int r = 0; r < 3; ++r) {
          const Regs cand{t[r], t[(r + 1) % 3], t[(r + 2) % 3], false};
          std::uint32_t d;
          const int k = continuation(cand, tris[i + 1], d);
          if (k && (best == 0 || k < best)) {
            best = k;
            run.start = cand;
          }
        }
      }
      Regs regs = run.start;
      ++i;
      while (i < tris.size()) {
        std::uint32_t d;
        const int k = continuation(regs, tris[i], d);
        if (!k) break;
        run.steps.push_back({k == 2, d});
        regs = regs.step(k == 2, d);
        ++i;
      }
      runs.push_back(std::move(run));
    }
  };
  for (std::size_t s = 0; s < st->num_strips(); ++s) add_strip(expand_strip_indices(st->strip(s), false));
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    const auto t = mesh.triangle(FaceId(static_cast<std::uint32_t>(f)));
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) add_strip({Tri{t[0].value, t[1].value, t[2].value}});
  }

  // Number vertices by first use (the decoder's numbering).
  std::vector<std::uint32_t> number(mesh.num_vertices(), kNone);
  vertex_order.clear();
  auto visit = [&](std::uint32_t v) {
    if (number[v] == kNone) {
      number[v] = static_cast<std::uint32_t>(vertex_order.size());
      vertex_order.push_back(v);
    }
  };
  for (const Run& r : runs) {
    visit(r.start.a), visit(r.start.b), visit(r.start.c);
    for (const auto& s : r.steps) visit(s.second);
  }

  std::string out;
  entropy::ByteWriter w(out);
  w.varint(mesh.num_faces());
  w.varint(vertex_order.size());
  w.varint(runs.size());
  std::string payload;
  StripCoderStats s;
  {
    entropy::RangeEncoder enc(payload);
    auto m = std::make_unique<Models>();
    Cache cache;
    std::uint32_t decoded = 0;
    int prev_new = 0, prev_swap = 0;
    auto ref = [&](std::uint32_t v, int pos) {
      const std::uint32_t n = number[v];
      const bool is_new = n == decoded;
      enc.encode(m->is_new[pos][prev_new], is_new);
      if (is_new) {
        ++decoded;
        ++s.new_refs;
      } else {
        const int c = cache.find(n);
        enc.encode(m->is_cached[pos], c >= 0);
        if (c >= 0) {
          m->cache_pos[pos].encode(enc, static_cast<std::uint32_t>(c));
          ++s.cache_refs;
        } else {
          m->global.encode(enc, decoded - 1 - n);
          ++s.global_refs;
        }
      }
      prev_new = is_new;
      cache.touch(n);
    };
    for (const Run& r : runs) {
      m->length.encode(enc, static_cast<std::uint32_t>(r.steps.size()));
      ref(r.start.a, 0), ref(r.start.b, 1), ref(r.start.c, 2);
      for (const auto& [swap, d] : r.steps) {
        enc.encode(m->swap[prev_swap], swap);
        prev_swap = swap;
        s.swaps += swap;
        ref(d, 3);
      }
    }
    enc.finish();
  }
  out += payload;
  if (stats) {
    s.strips = runs.size();
    s.triangles = mesh.num_faces();
    *stats = s;
  }
  return out;
}

Result<DecodedStrips> decode_strip_connectivity(std::span<const std::uint8_t> bytes, std::uint64_t max_triangles,
                                                std::uint64_t max_vertices) {
  entropy::ByteReader header(bytes);
  std::uint64_t nt = 0, nv = 0, nr = 0;
  if (!header.varint(nt) || !header.varint(nv) || !header.varint(nr))
    return make_error(ErrorCode::kTruncated, "strips: header ends early");
  const std::size_t pos = header.offset();
  if (nt > max_triangles || nt > 2048 * (bytes.size() - pos + 1))
    return make_error(ErrorCode::kCorrupt, fmt::format("strips: {} triangles declared", nt));
  if (nv > max_vertices || nv > 3 * nt)
    return make_error(ErrorCode::kCorrupt, fmt::format("strips: {} vertices declared for {} triangles", nv, nt));
  if (nr > nt || (nt > 0 && nr == 0))
    return make_error(ErrorCode::kCorrupt, fmt::format("strips: {} strips for {} triangles", nr, nt));
  DecodedStrips out;
  out.triangles.reserve(static_cast<std::size_t>(nt));
  entropy::RangeDecoder dec(bytes.data() + pos, bytes.size() - pos);
  auto m = std::make_unique<Models>();
  Cache cache;
  std::uint32_t decoded = 0;
  int prev_new = 0, prev_swap = 0;
  Status bad;
  auto ref = [&](int p) -> std::uint32_t {
    std::uint32_t n;
    const bool is_new = dec.decode(m->is_new[p][prev_new]);
    if (is_new) {
      if (decoded >= nv) {
        bad = make_error(ErrorCode::kCorrupt, "strips: more vertices than declared");
        return 0;
      }
      n = decoded++;
    } else if (dec.decode(m->is_cached[p])) {
      const int c = static_cast<int>(m->cache_pos[p].decode(dec));
      if (c >= cache.count) {
        bad = make_error(ErrorCode::kCorrupt, "strips: cache reference to an empty slot");
        return 0;
      }
      n = cache.slot[c];
    } else {
      const std::uint32_t u = m->global.decode(dec);
      if (u >= decoded) {
        bad = make_error(ErrorCode::kCorrupt, "strips: reference to an undecoded vertex");
        return 0;
      }
      n = decoded - 1 - u;
    }
    prev_new = is_new;
    cache.touch(n);
    return n;
  };
  for (std::uint64_t r = 0; r < nr; ++r) {
    const std::uint64_t len = std::uint64_t{m->length.decode(dec)} + 1;
    if (len > nt - out.triangles.size() || (r + 1 == nr && len != nt - out.triangles.size()) ||
        nt - out.triangles.size() - len < nr - r - 1)
      return make_error(ErrorCode::kCorrupt, fmt::format("strips: strip {} length {} does not fit", r, len));
    Regs regs;
    regs.a = ref(0);
    regs.b = ref(1);
    regs.c = ref(2);
    if (!bad.ok()) return bad.take_error();
    out.triangles.push_back(regs.tri());
    for (std::uint64_t i = 1; i < len; ++i) {
      const bool swap = dec.decode(m->swap[prev_swap]);
      prev_swap = swap;
      const std::uint32_t d = ref(3);
      if (!bad.ok()) return bad.take_error();
      regs = regs.step(swap, d);
      out.triangles.push_back(regs.tri());
    }
    if (dec.overrun()) return make_error(ErrorCode::kTruncated, "strips: stream ends early");
  }
  if (decoded != nv)
    return make_error(ErrorCode::kCorrupt, fmt::format("strips: {} vertices decoded, {} declared", decoded, nv));
  out.vertices = decoded;
  return out;
}

}  // namespace tessera::strips
