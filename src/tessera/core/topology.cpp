// Topology report: counts, manifoldness, orientation, Euler characteristic and genus, degeneracies, histograms,
// and the storage cost of the triangle list / indexed / indexed-with-adjacency structures (seed 000, slides
// 26-31). Everything is derived from one EdgeIndex pass plus union-find over faces and over vertex corners.
#include "tessera/core/topology.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>

#include "tessera/core/edge_index.h"

namespace tessera {
namespace {

class UnionFind {
 public:
  explicit UnionFind(std::size_t n) : parent_(n) { std::iota(parent_.begin(), parent_.end(), 0u); }
  std::uint32_t find(std::uint32_t x) {
    while (parent_[x] != x) {
      parent_[x] = parent_[parent_[x]];
      x = parent_[x];
    }
    return x;
  }
  void unite(std::uint32_t a, std::uint32_t b) {
    a = find(a);
    b = find(b);
    if (a != b) parent_[std::max(a, b)] = std::min(a, b);
  }

 private:
  std::vector<std::uint32_t> parent_;
};

std::uint64_t ref_bits(std::uint64_t n) {
  std::uint64_t b = 1;
  while (b < 64 && (1ull << b) < n) ++b;
  return b;
}

}  // namespace

StorageCost storage_cost(std::uint64_t vertices, std::uint64_t faces, std::uint64_t corners) {
  StorageCost s;
  const std::uint64_t geometry = 3 * vertices * 32;
  s.triangle_list = corners * 3 * 32;
  s.indexed = corners * ref_bits(vertices) + geometry;
  s.indexed_adjacency = corners * (ref_bits(vertices) + ref_bits(faces)) + geometry;
  return s;
}

Result<TopologyReport> analyze_topology(const Mesh& mesh) {
  TESSERA_TRY(mesh.validate());
  TopologyReport r;
  const std::size_t nv = mesh.num_vertices(), nf = mesh.num_faces(), nc = mesh.num_corners();
  const auto idx = mesh.indices();
  const auto fb = mesh.face_begin();
  r.vertices = nv;
  r.faces = nf;
  r.bbox = mesh.bounding_box();

  std::vector<std::uint8_t> used(nv, 0);
  for (VertexId v : idx) used[v.value] = 1;
  r.used_vertices = static_cast<std::uint64_t>(std::count(used.begin(), used.end(), 1));

  const EdgeIndex E(mesh);
  const std::size_t ne = E.num_edges();
  r.edges = ne;

  // Faces: degree histogram, degeneracy.
  for (std::size_t f = 0; f < nf; ++f) {
    const std::uint32_t d = fb[f + 1] - fb[f];
    r.face_degrees[d]++;
    bool repeated = false;
    for (std::uint32_t i = fb[f]; i < fb[f + 1] && !repeated; ++i)
      for (std::uint32_t j = i + 1; j < fb[f + 1]; ++j)
        if (idx[i] == idx[j]) { repeated = true; break; }
    bool zero_area = false;
    if (!repeated) {
      Vec3d area;  // vector area (Newell) of the polygon
      const Vec3d p0(mesh.position(idx[fb[f]]));
      for (std::uint32_t i = fb[f] + 1; i + 1 < fb[f + 1]; ++i)
        area += cross(Vec3d(mesh.position(idx[i])) - p0, Vec3d(mesh.position(idx[i + 1])) - p0);
      zero_area = norm2(area) == 0.0;
    }
    if (repeated || zero_area) r.degenerate_faces++;
  }

  // Duplicate faces: same vertex set as an earlier face.
  {
    std::vector<std::uint32_t> key_begin(nf + 1, 0);
    std::vector<std::uint32_t> keys(idx.size());
    for (std::size_t f = 0; f < nf; ++f) {
      for (std::uint32_t i = fb[f]; i < fb[f + 1]; ++i) keys[i] = idx[i].value;
      std::sort(keys.begin() + fb[f], keys.begin() + fb[f + 1]);
    }
    std::vector<std::uint32_t> order(nf);
    std::iota(order.begin(), order.end(), 0u);
    auto less = [&](std::uint32_t a, std::uint32_t b) {
      return std::lexicographical_compare(keys.begin() + fb[a], keys.begin() + fb[a + 1], keys.begin() + fb[b],
                                          keys.begin() + fb[b + 1]);
    };
    std::sort(order.begin(), order.end(), less);
    for (std::size_t i = 1; i < nf; ++i)
      if (!less(order[i - 1], order[i])) r.duplicate_faces++;
  }

  // Edges: boundary / manifold / non-manifold, orientation.
  std::vector<std::uint32_t> valence(nv, 0);
  UnionFind faces_uf(nf);
  UnionFind corner_uf(nc);  // corners at the same vertex joined across manifold edges
  std::vector<std::uint8_t> edge_kind(ne, 0);  // 1 boundary, 2 manifold, 3 non-manifold
  for (std::size_t e = 0; e < ne; ++e) {
    const EdgeId eid(static_cast<std::uint32_t>(e));
    const auto hs = E.half_edges(eid);
    valence[E.v0(eid).value]++;
    valence[E.v1(eid).value]++;
    for (std::size_t k = 1; k < hs.size(); ++k) faces_uf.unite(E.face_of(hs[0]).value, E.face_of(hs[k]).value);
    if (hs.size() == 1) {
      r.boundary_edges++;
      edge_kind[e] = 1;
    } else if (hs.size() == 2) {
      edge_kind[e] = 2;
      const bool same_dir = E.from(hs[0]) == E.from(hs[1]);
      if (same_dir) r.inconsistent_edges++;
      // Corner of half-edge h at vertex x: h itself if h starts at x, else next(h).
      for (VertexId x : {E.v0(eid), E.v1(eid)}) {
        const CornerId c0 = E.from(hs[0]) == x ? hs[0] : E.next_in_face(hs[0]);
        const CornerId c1 = E.from(hs[1]) == x ? hs[1] : E.next_in_face(hs[1]);
        corner_uf.unite(c0.value, c1.value);
      }
    } else {
      r.nonmanifold_edges++;
      edge_kind[e] = 3;
    }
  }

  // Non-manifold vertices: corners of a vertex in more than one fan.
  {
    std::vector<std::uint32_t> root(nv, UINT32_MAX);
    std::vector<std::uint8_t> bad(nv, 0);
    for (std::size_t c = 0; c < nc; ++c) {
      const std::uint32_t v = idx[c].value;
      const std::uint32_t rc = corner_uf.find(static_cast<std::uint32_t>(c));
      if (root[v] == UINT32_MAX) root[v] = rc;
      else if (root[v] != rc) bad[v] = 1;
    }
    r.nonmanifold_vertices = static_cast<std::uint64_t>(std::count(bad.begin(), bad.end(), 1));
    // A vertex on a non-manifold edge is non-manifold even if all its faces share that edge.
    for (std::size_t e = 0; e < ne; ++e)
      if (edge_kind[e] == 3) {
        const EdgeId eid(static_cast<std::uint32_t>(e));
        for (VertexId x : {E.v0(eid), E.v1(eid)})
          if (!bad[x.value]) { bad[x.value] = 1; r.nonmanifold_vertices++; }
      }
    // Components: number each face class.
    std::vector<std::uint32_t> comp_of_face(nf);
    std::vector<std::uint32_t> comp_id(nf, UINT32_MAX);
    std::uint32_t ncomp = 0;
    for (std::size_t f = 0; f < nf; ++f) {
      const std::uint32_t rt = faces_uf.find(static_cast<std::uint32_t>(f));
      if (comp_id[rt] == UINT32_MAX) comp_id[rt] = ncomp++;
      comp_of_face[f] = comp_id[rt];
    }
    r.components = ncomp;
    std::vector<ComponentInfo> comps(ncomp);
    for (std::size_t f = 0; f < nf; ++f) comps[comp_of_face[f]].faces++;
    for (std::size_t e = 0; e < ne; ++e) {
      const EdgeId eid(static_cast<std::uint32_t>(e));
      ComponentInfo& ci = comps[comp_of_face[E.face_of(E.half_edges(eid)[0]).value]];
      ci.edges++;
      if (edge_kind[e] == 3) ci.manifold = false;
    }
    // Vertices per component (a vertex shared by two components counts in each).
    {
      std::vector<std::pair<std::uint32_t, std::uint32_t>> vc;  // (vertex, component) pairs, deduplicated
      vc.reserve(nc);
      for (std::size_t c = 0; c < nc; ++c) vc.emplace_back(idx[c].value, comp_of_face[E.face_of(CornerId(static_cast<std::uint32_t>(c))).value]);
      std::sort(vc.begin(), vc.end());
      vc.erase(std::unique(vc.begin(), vc.end()), vc.end());
      for (auto [v, c] : vc) comps[c].vertices++;
      // A component is non-manifold when one of its vertices has corners in several fans within the component.
      std::vector<std::array<std::uint32_t, 3>> vcr;  // (vertex, component, fan root)
      vcr.reserve(nc);
      for (std::size_t c = 0; c < nc; ++c)
        vcr.push_back({idx[c].value, comp_of_face[E.face_of(CornerId(static_cast<std::uint32_t>(c))).value],
                       corner_uf.find(static_cast<std::uint32_t>(c))});
      std::sort(vcr.begin(), vcr.end());
      vcr.erase(std::unique(vcr.begin(), vcr.end()), vcr.end());
      for (std::size_t i = 1; i < vcr.size(); ++i)
        if (vcr[i][0] == vcr[i - 1][0] && vcr[i][1] == vcr[i - 1][1]) comps[vcr[i][1]].manifold = false;
    }

    // Boundary loops: pair incoming with outgoing boundary half-edges at each vertex, union the pairs.
    {
      std::vector<std::uint32_t> bedge;  // boundary edge ids
      std::vector<std::uint32_t> bslot(ne, UINT32_MAX);
      for (std::size_t e = 0; e < ne; ++e)
        if (edge_kind[e] == 1) {
          bslot[e] = static_cast<std::uint32_t>(bedge.size());
          bedge.push_back(static_cast<std::uint32_t>(e));
        }
      UnionFind loops(bedge.size());
      // Per vertex: list of (boundary slot, is_outgoing).
      std::vector<std::uint32_t> vb(nv + 1, 0);
      for (std::uint32_t e : bedge) {
        const EdgeId eid(e);
        vb[E.v0(eid).value + 1]++;
        vb[E.v1(eid).value + 1]++;
      }
      for (std::size_t v = 0; v < nv; ++v) vb[v + 1] += vb[v];
      std::vector<std::pair<std::uint32_t, bool>> inc(vb[nv]);
      std::vector<std::uint32_t> fill(vb.begin(), vb.end() - 1);
      for (std::uint32_t e : bedge) {
        const EdgeId eid(e);
        const CornerId h = E.half_edges(eid)[0];
        inc[fill[E.from(h).value]++] = {bslot[e], true};
        inc[fill[E.to(h).value]++] = {bslot[e], false};
      }
      for (std::size_t v = 0; v < nv; ++v) {
        std::vector<std::uint32_t> ins, outs;
        if (vb[v + 1] - vb[v] < 2) continue;
        for (std::uint32_t i = vb[v]; i < vb[v + 1]; ++i) (inc[i].second ? outs : ins).push_back(inc[i].first);
        const std::size_t k = std::min(ins.size(), outs.size());
        for (std::size_t i = 0; i < k; ++i) loops.unite(ins[i], outs[i]);
        // Leftovers (inconsistent orientation around the vertex): pair them among themselves.
        std::vector<std::uint32_t> rest(ins.begin() + static_cast<std::ptrdiff_t>(k), ins.end());
        rest.insert(rest.end(), outs.begin() + static_cast<std::ptrdiff_t>(k), outs.end());
        for (std::size_t i = 0; i + 1 < rest.size(); i += 2) loops.unite(rest[i], rest[i + 1]);
      }
      for (std::size_t s = 0; s < bedge.size(); ++s)
        if (loops.find(static_cast<std::uint32_t>(s)) == s) {
          r.boundary_loops++;
          comps[comp_of_face[E.face_of(E.half_edges(EdgeId(bedge[s]))[0]).value]].boundary_loops++;
        }
    }

    // Orientability: propagate a flip bit across manifold edges; a conflict makes the component non-orientable.
    {
      std::vector<std::int8_t> flip(nf, -1);
      std::vector<std::uint32_t> stack;
      // face -> its edges via corners.
      for (std::size_t s = 0; s < nf; ++s) {
        if (flip[s] >= 0) continue;
        flip[s] = 0;
        stack.push_back(static_cast<std::uint32_t>(s));
        while (!stack.empty()) {
          const std::uint32_t f = stack.back();
          stack.pop_back();
          for (std::uint32_t c = fb[f]; c < fb[f + 1]; ++c) {
            const EdgeId e = E.edge_of(CornerId(c));
            if (!e.valid() || edge_kind[e.value] != 2) continue;
            const auto hs = E.half_edges(e);
            const CornerId other = hs[0].value == c ? hs[1] : hs[0];
            const std::uint32_t g = E.face_of(other).value;
            if (g == f) continue;
            const bool same_dir = E.from(hs[0]) == E.from(hs[1]);
            const std::int8_t want = static_cast<std::int8_t>(flip[f] ^ (same_dir ? 1 : 0));
            if (flip[g] < 0) {
              flip[g] = want;
              stack.push_back(g);
            } else if (flip[g] != want) {
              comps[comp_of_face[f]].orientable = false;
            }
          }
        }
      }
    }
    std::int64_t genus = 0;
    for (auto& ci : comps) {
      ci.euler = static_cast<std::int64_t>(ci.vertices) - static_cast<std::int64_t>(ci.edges) +
                 static_cast<std::int64_t>(ci.faces);
      if (!ci.orientable) r.orientable = false;
      if (ci.orientable && ci.manifold) {
        ci.genus = (2 - ci.euler - static_cast<std::int64_t>(ci.boundary_loops)) / 2;
        genus += ci.genus;
      }
    }
    r.genus = genus;
    std::stable_sort(comps.begin(), comps.end(),
                     [](const ComponentInfo& a, const ComponentInfo& b) { return a.faces > b.faces; });
    r.component_info = std::move(comps);
  }

  r.euler = static_cast<std::int64_t>(r.used_vertices) - static_cast<std::int64_t>(ne) + static_cast<std::int64_t>(nf);

  // Valence histogram and entropy over used vertices.
  for (std::size_t v = 0; v < nv; ++v)
    if (used[v]) r.valences[valence[v]]++;
  if (r.used_vertices > 0) {
    double h = 0.0;
    for (auto [k, n] : r.valences) {
      const double p = double(n) / double(r.used_vertices);
      h -= p * std::log2(p);
    }
    r.valence_entropy = h;
  }
  r.storage = storage_cost(nv, nf, nc);
  return r;
}

}  // namespace tessera
