// Topological surgery, the entropy coding of the connectivity section with our adaptive range coder.
//
// Taubin & Rossignac (1998) store the vertex tree as a table of runs (run length, leaf/branch bit, last-run bit)
// and the triangle tree the same way, plus one marching bit per triangle of a run; we keep that structure and
// replace their fixed-width fields by adaptive models (entropy/range_coder.h): run lengths with an Exp-Golomb
// style UIntModel, the run-ending bit (leaf or branching) in a context of the run's length, the branching degree
// of vertex-tree nodes (trees of non-triangulated vertex fans can branch more than twice), and the marching bits
// (left/right) in a context of the two previous marching bits of the run (regular strips alternate). One stream,
// in this order: meta (piece count, dummy vertices, glue map, degenerate faces, as in our Edgebreaker), every
// piece's vertex tree, every piece's jump edges, every piece's triangle tree runs, then all marching bits; the
// sub-streams' byte boundaries give the bits/vertex split that `encode --json` reports.
#include <algorithm>

#include <fmt/format.h>

#include "tessera/codec/surgery/surgery_parts.h"
#include "tessera/entropy/range_coder.h"

namespace tessera::codec::surgery {
namespace {

using entropy::BitModel;

struct Models {
  entropy::UIntModel<32, 2> m_count, m_delta, m_id;
  entropy::UIntModel<32, 2> vst_len;
  BitModel vst_term[3];
  entropy::UIntModel<32, 1> vst_branch;
  entropy::UIntModel<32, 2> j_count, j_a, j_slot;
  entropy::SIntModel<32, 2> j_b;
  entropy::UIntModel<32, 2> tri_len[2];
  BitModel tri_term[3];
  BitModel march[9];
};

int len_ctx(std::uint64_t len) { return len == 0 ? 0 : len == 1 ? 1 : 2; }

Error corrupt(std::string what) { return make_error(ErrorCode::kCorrupt, "connectivity section: " + what); }
Error truncated() { return make_error(ErrorCode::kTruncated, "connectivity section: truncated"); }

// Largest count of decisions a stream of `bytes` bytes can carry (a bit model never exceeds p = 65497/65536).
std::uint64_t justified(std::size_t bytes) { return (static_cast<std::uint64_t>(bytes) + 8) * 9400; }

}  // namespace

std::string write_connectivity(const Meta& meta, std::span<const ComponentSymbols> comps, BitSplit* split) {
  std::string out;
  entropy::RangeEncoder enc(out);
  Models md;
  BitSplit sp;
  std::uint64_t mark = 0;
  auto section = [&](std::uint64_t& field) {
    const std::uint64_t now = enc.bytes_so_far();
    field = 8 * (now - mark);
    mark = now;
  };
  // meta
  md.m_count.encode(enc, static_cast<std::uint32_t>(comps.size()));
  md.m_count.encode(enc, static_cast<std::uint32_t>(meta.trav_vertices));
  md.m_count.encode(enc, static_cast<std::uint32_t>(meta.isolated));
  md.m_count.encode(enc, static_cast<std::uint32_t>(meta.dummies.size()));
  std::uint32_t prev = 0;
  for (std::size_t i = 0; i < meta.dummies.size(); ++i) {
    md.m_delta.encode(enc, meta.dummies[i] - (i ? prev + 1 : 0));
    prev = meta.dummies[i];
  }
  md.m_count.encode(enc, static_cast<std::uint32_t>(meta.glue.size()));
  for (std::size_t i = 0; i < meta.glue.size(); ++i) {
    md.m_delta.encode(enc, meta.glue[i].first - (i ? prev + 1 : 0));
    prev = meta.glue[i].first;
    md.m_id.encode(enc, meta.glue[i].second);
  }
  md.m_count.encode(enc, static_cast<std::uint32_t>(meta.degenerate.size()));
  for (const auto& d : meta.degenerate)
    for (int k = 0; k < 3; ++k) md.m_id.encode(enc, d[k]);
  section(sp.meta);
  // vertex trees: runs of single-child vertices ended by a leaf or a branching vertex
  for (const ComponentSymbols& c : comps) {
    std::uint32_t len = 0;
    for (const std::uint32_t k : c.child_count) {
      if (k == 1) {
        ++len;
        continue;
      }
      md.vst_len.encode(enc, len);
      enc.encode(md.vst_term[len_ctx(len)], k != 0);
      if (k != 0) md.vst_branch.encode(enc, k - 2);
      ++sp.vst_runs;
      len = 0;
    }
  }
  section(sp.vst);
  // jump edges
  for (const ComponentSymbols& c : comps) {
    std::vector<Jump> js(c.jumps.begin(), c.jumps.end());
    std::sort(js.begin(), js.end(),
              [](const Jump& x, const Jump& y) { return x.a != y.a ? x.a < y.a : x.slot_a < y.slot_a; });
    md.j_count.encode(enc, static_cast<std::uint32_t>(js.size()));
    std::uint32_t pa = 0;
    for (const Jump& j : js) {
      md.j_a.encode(enc, j.a - pa);
      pa = j.a;
      md.j_slot.encode(enc, j.slot_a);
      md.j_b.encode(enc, static_cast<std::int32_t>(j.b) - static_cast<std::int32_t>(j.a));
      md.j_slot.encode(enc, j.slot_b);
    }
  }
  section(sp.jumps);
  // triangle trees: run lengths and run ends
  int last_end = 0;
  for (const ComponentSymbols& c : comps) {
    std::uint32_t len = 0;
    for (const std::uint8_t k : c.tri_kind) {
      if (k == kLeft || k == kRight) {
        ++len;
        continue;
      }
      md.tri_len[last_end].encode(enc, len);
      enc.encode(md.tri_term[len_ctx(len)], k == kBranch);
      last_end = k == kBranch;
      ++sp.triangle_runs;
      len = 0;
    }
  }
  section(sp.tree);
  // marching bits
  for (const ComponentSymbols& c : comps) {
    int p1 = 2, p2 = 2;
    for (const std::uint8_t k : c.tri_kind) {
      if (k != kLeft && k != kRight) {
        p1 = p2 = 2;
        continue;
      }
      const int bit = k == kRight;
      enc.encode(md.march[p1 * 3 + p2], bit);
      p2 = p1;
      p1 = bit;
    }
  }
  enc.finish();
  sp.marching = 8 * (out.size() - mark);
  if (split) *split = sp;
  return out;
}

Result<DecodedConnectivity> read_connectivity(std::span<const std::uint8_t> bytes, std::uint64_t num_vertices,
                                              std::uint64_t num_faces) {
  entropy::RangeDecoder dec(bytes.data(), bytes.size());
  Models md;
  const std::uint64_t budget = justified(bytes.size());
  // --- meta ---
  const std::uint64_t ncomp = md.m_count.decode(dec);
  const std::uint64_t trav = md.m_count.decode(dec);
  const std::uint64_t n_isolated = md.m_count.decode(dec);
  if (dec.overrun()) return truncated();
  if (ncomp > budget || trav > budget) return corrupt("more pieces or vertices than the section can code");
  if (trav > 6 * num_faces || ncomp > num_faces || ncomp > trav) return corrupt("vertex or piece count exceeds what the faces allow");
  if (n_isolated > num_vertices) return corrupt("isolated vertex count exceeds the vertex count");
  const std::uint64_t n_dummies = md.m_count.decode(dec);
  if (n_dummies > trav) return corrupt("dummy count exceeds the vertex count");
  std::vector<std::uint32_t> dummies(static_cast<std::size_t>(n_dummies));
  std::uint64_t prev = 0;
  for (std::size_t i = 0; i < dummies.size(); ++i) {
    const std::uint64_t id = md.m_delta.decode(dec) + (i ? prev + 1 : 0);
    if (dec.overrun()) return truncated();
    if (id >= trav) return corrupt("dummy vertex id out of range");
    dummies[i] = static_cast<std::uint32_t>(id);
    prev = id;
  }
  const std::uint64_t n_glue = md.m_count.decode(dec);
  if (n_glue + n_dummies > trav) return corrupt("more dummy and glued vertices than vertices");
  std::vector<std::pair<std::uint32_t, std::uint32_t>> glue(static_cast<std::size_t>(n_glue));
  for (std::size_t i = 0; i < glue.size(); ++i) {
    const std::uint64_t id = md.m_delta.decode(dec) + (i ? prev + 1 : 0);
    const std::uint32_t rep = md.m_id.decode(dec);
    if (dec.overrun()) return truncated();
    if (id >= trav) return corrupt("glued vertex id out of range");
    glue[i] = {static_cast<std::uint32_t>(id), rep};
    prev = id;
  }
  const std::uint64_t n_degenerate = md.m_count.decode(dec);
  if (dec.overrun()) return truncated();
  if (n_degenerate > num_faces || n_degenerate > budget) return corrupt("more degenerate faces than faces");
  const std::uint64_t mesh_vertices = trav - n_dummies - n_glue;
  if (mesh_vertices + n_isolated != num_vertices)
    return corrupt(fmt::format("vertex counts give {} vertices, header says {}", mesh_vertices + n_isolated,
                               num_vertices));
  std::vector<std::array<std::uint32_t, 3>> degenerate(static_cast<std::size_t>(n_degenerate));
  for (auto& d : degenerate) {
    for (int k = 0; k < 3; ++k) {
      d[k] = md.m_id.decode(dec);
      if (d[k] >= num_vertices) return corrupt("degenerate face references a missing vertex");
    }
    if (dec.overrun()) return truncated();
  }
  // --- vertex trees (flat arrays for all pieces: per-piece overhead stays a few offsets) ---
  if (3 * ncomp > trav) return corrupt("more pieces than their vertices allow");
  std::vector<std::uint32_t> children;
  std::vector<std::size_t> vbegin{0};
  for (std::uint64_t ci = 0; ci < ncomp; ++ci) {
    std::uint64_t pending = 1;
    while (pending > 0) {
      --pending;
      const std::uint64_t len = md.vst_len.decode(dec);
      const bool branch = dec.decode(md.vst_term[len_ctx(len)]);
      std::uint64_t k = 0;
      if (branch) k = 2 + static_cast<std::uint64_t>(md.vst_branch.decode(dec));
      if (dec.overrun()) return truncated();
      if (children.size() + len + 1 > trav || k > trav)
        return corrupt("vertex trees have more vertices than the meta section");
      children.insert(children.end(), static_cast<std::size_t>(len), 1u);
      children.push_back(static_cast<std::uint32_t>(k));
      pending += k;
    }
    vbegin.push_back(children.size());
  }
  if (children.size() != trav) return corrupt("vertex trees have fewer vertices than the meta section");
  // --- jump edges ---
  const std::uint64_t real_faces = num_faces - n_degenerate;
  const std::uint64_t face_budget = 4 * real_faces;  // real faces plus at most one dummy face per boundary edge
  std::uint64_t closed_faces = 0;
  std::vector<Jump> jumps;
  std::vector<std::size_t> jbegin{0};
  for (std::uint64_t ci = 0; ci < ncomp; ++ci) {
    const std::uint64_t nj = md.j_count.decode(dec);
    if (dec.overrun()) return truncated();
    if (nj > face_budget || nj > budget) return corrupt("more jump edges than the section can code");
    const std::int64_t nv = static_cast<std::int64_t>(vbegin[ci + 1] - vbegin[ci]);
    const std::uint64_t n = 2 * (static_cast<std::uint64_t>(nv) - 1 + nj);
    if (n < 3 || closed_faces + (n - 2) > face_budget)
      return corrupt("pieces have more triangles than the header allows");
    closed_faces += n - 2;
    std::uint64_t pa = 0;
    for (std::uint64_t i = 0; i < nj; ++i) {
      const std::uint64_t a = pa + md.j_a.decode(dec);
      const std::uint32_t sa = md.j_slot.decode(dec);
      const std::int64_t b = static_cast<std::int64_t>(a) + md.j_b.decode(dec);
      const std::uint32_t sb = md.j_slot.decode(dec);
      if (dec.overrun()) return truncated();
      if (a >= static_cast<std::uint64_t>(nv) || b < 0 || b >= nv) return corrupt("jump edge end out of range");
      jumps.push_back({static_cast<std::uint32_t>(a), sa, static_cast<std::uint32_t>(b), sb});
      pa = a;
    }
    jbegin.push_back(jumps.size());
  }
  if (num_faces - n_degenerate > closed_faces) return corrupt("fewer triangles than the header says");
  auto polygon = [&](std::uint64_t ci) {
    return 2 * (vbegin[ci + 1] - vbegin[ci] - 1 + jbegin[ci + 1] - jbegin[ci]);
  };
  // --- triangle trees (run structure; single-child nodes get their side from the marching bits) ---
  int last_end = 0;
  std::vector<std::uint8_t> kinds;
  std::vector<std::size_t> tbegin{0};
  for (std::uint64_t ci = 0; ci < ncomp; ++ci) {
    const std::uint64_t nt = polygon(ci) - 2;
    std::uint64_t pending = 1, have = 0;
    while (pending > 0) {
      --pending;
      const std::uint64_t len = md.tri_len[last_end].decode(dec);
      const bool branch = dec.decode(md.tri_term[len_ctx(len)]);
      if (dec.overrun()) return truncated();
      if (have + len + 1 > nt) return corrupt("triangle tree has more triangles than its polygon");
      kinds.insert(kinds.end(), static_cast<std::size_t>(len), kLeft);
      kinds.push_back(branch ? kBranch : kLeaf);
      have += len + 1;
      last_end = branch;
      pending += branch ? 2 : 0;
    }
    if (have != nt) return corrupt("triangle tree has fewer triangles than its polygon");
    tbegin.push_back(kinds.size());
  }
  // --- marching bits ---
  {
    int p1 = 2, p2 = 2;
    for (std::uint8_t& k : kinds) {
      if (k != kLeft) {
        p1 = p2 = 2;
        continue;
      }
      const int bit = dec.decode(md.march[p1 * 3 + p2]);
      if (bit) k = kRight;
      p2 = p1;
      p1 = bit;
    }
  }
  if (dec.overrun()) return truncated();
  // --- traversal ids -> final ids ---
  DecodedConnectivity out;
  out.final_of.resize(static_cast<std::size_t>(trav));
  out.parent.resize(static_cast<std::size_t>(trav), kNone);
  {
    std::size_t di = 0, gi = 0;
    std::uint32_t nfinal = 0;
    for (std::uint32_t t = 0; t < trav; ++t) {
      if (di < dummies.size() && dummies[di] == t) {
        ++di;
        if (gi < glue.size() && glue[gi].first == t) return corrupt("a vertex is both dummy and glued");
        out.final_of[t] = kDummy;
      } else if (gi < glue.size() && glue[gi].first == t) {
        if (glue[gi].second >= nfinal) return corrupt("glued vertex refers to a later vertex");
        out.final_of[t] = glue[gi++].second;
      } else {
        out.final_of[t] = nfinal++;
      }
    }
    if (nfinal != mesh_vertices) return corrupt("glue map inconsistent");
  }
  // --- rebuild every piece ---
  Mesh& mesh = out.mesh;
  mesh.reserve_vertices(static_cast<std::size_t>(num_vertices));
  for (std::uint64_t v = 0; v < num_vertices; ++v) mesh.add_vertex({0, 0, 0});
  mesh.reserve_faces(static_cast<std::size_t>(num_faces), static_cast<std::size_t>(3 * num_faces));  // <= closed_faces
  for (std::uint64_t ci = 0; ci < ncomp; ++ci) {
    const std::span<const std::uint32_t> cc(children.data() + vbegin[ci], vbegin[ci + 1] - vbegin[ci]);
    const std::uint32_t offset = static_cast<std::uint32_t>(vbegin[ci]);
    {  // vertex-tree parents
      std::vector<std::pair<std::uint32_t, std::uint32_t>> st;
      for (std::uint32_t w = 0; w < cc.size(); ++w) {
        while (!st.empty() && st.back().second == 0) st.pop_back();
        if (!st.empty()) {
          out.parent[offset + w] = offset + st.back().first;
          --st.back().second;
        }
        st.emplace_back(w, cc[w]);
      }
    }
    auto loop = bounding_loop(cc, std::span<const Jump>(jumps.data() + jbegin[ci], jbegin[ci + 1] - jbegin[ci]));
    if (!loop.ok()) return loop.take_error();
    auto tris = triangulate(std::span<const std::uint8_t>(kinds.data() + tbegin[ci], tbegin[ci + 1] - tbegin[ci]),
                            static_cast<std::uint32_t>(polygon(ci)));
    if (!tris.ok()) return tris.take_error();
    for (const auto& t : *tris) {
      std::uint32_t f[3];
      bool dummy = false;
      for (int k = 0; k < 3; ++k) {
        f[k] = out.final_of[offset + (*loop)[t[k]]];
        dummy |= f[k] == kDummy;
      }
      if (dummy) continue;
      if (mesh.num_faces() + n_degenerate >= num_faces) return corrupt("more faces than the header says");
      mesh.add_triangle(f[0], f[1], f[2]);
    }
  }
  out.manifold_faces = mesh.num_faces();
  if (out.manifold_faces + n_degenerate != num_faces)
    return corrupt(fmt::format("{} faces decoded, header says {}", out.manifold_faces + n_degenerate, num_faces));
  for (const auto& d : degenerate) mesh.add_triangle(d[0], d[1], d[2]);
  return out;
}

}  // namespace tessera::codec::surgery
