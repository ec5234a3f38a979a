// EdgeIndex construction in linear time: half-edges are bucketed by their lower endpoint with a counting sort,
// then each bucket is sorted by the upper endpoint so equal pairs become runs; each run is one undirected edge.
#include "tessera/core/edge_index.h"

#include <algorithm>

namespace tessera {

EdgeIndex::EdgeIndex(const Mesh& mesh) {
  const std::size_t nc = mesh.num_corners(), nv = mesh.num_vertices(), nf = mesh.num_faces();
  mesh_indices_.resize(nc);
  next_.resize(nc);
  prev_.resize(nc);
  face_of_.resize(nc);
  const auto idx = mesh.indices();
  const auto fb = mesh.face_begin();
  for (std::size_t c = 0; c < nc; ++c) mesh_indices_[c] = idx[c].value;
  for (std::size_t f = 0; f < nf; ++f) {
    const std::uint32_t b = fb[f], e = fb[f + 1];
    for (std::uint32_t c = b; c < e; ++c) {
      next_[c] = (c + 1 == e) ? b : c + 1;
      prev_[c] = (c == b) ? e - 1 : c - 1;
      face_of_[c] = static_cast<std::uint32_t>(f);
    }
  }
  // Counting sort of non-degenerate half-edges by lower endpoint.
  std::vector<std::uint32_t> bucket(nv + 1, 0);
  for (std::size_t c = 0; c < nc; ++c) {
    const std::uint32_t a = mesh_indices_[c], b = mesh_indices_[next_[c]];
    if (a != b) bucket[std::min(a, b) + 1]++;
  }
  for (std::size_t v = 0; v < nv; ++v) bucket[v + 1] += bucket[v];
  std::vector<std::uint32_t> order(bucket[nv]);
  {
    std::vector<std::uint32_t> fill(bucket.begin(), bucket.end() - 1);
    for (std::size_t c = 0; c < nc; ++c) {
      const std::uint32_t a = mesh_indices_[c], b = mesh_indices_[next_[c]];
      if (a != b) order[fill[std::min(a, b)]++] = static_cast<std::uint32_t>(c);
    }
  }
  auto upper = [&](std::uint32_t c) { return std::max(mesh_indices_[c], mesh_indices_[next_[c]]); };
  edge_of_.assign(nc, EdgeId());
  half_edges_.reserve(order.size());
  edge_begin_.reserve(order.size() / 2 + 2);
  ends_.reserve(order.size() + 2);
  edge_begin_.push_back(0);
  for (std::size_t v = 0; v < nv; ++v) {
    auto first = order.begin() + bucket[v], last = order.begin() + bucket[v + 1];
    if (last - first > 1)
      std::sort(first, last, [&](std::uint32_t x, std::uint32_t y) {
        const std::uint32_t ux = upper(x), uy = upper(y);
        return ux != uy ? ux < uy : x < y;
      });
    for (auto it = first; it != last;) {
      const std::uint32_t u = upper(*it);
      const EdgeId e(static_cast<std::uint32_t>(edge_begin_.size() - 1));
      auto run = it;
      while (run != last && upper(*run) == u) {
        edge_of_[*run] = e;
        half_edges_.push_back(CornerId(*run));
        ++run;
      }
      edge_begin_.push_back(static_cast<std::uint32_t>(half_edges_.size()));
      ends_.push_back(VertexId(static_cast<std::uint32_t>(v)));
      ends_.push_back(VertexId(u));
      it = run;
    }
  }
}

}  // namespace tessera
