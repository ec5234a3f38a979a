// Independent topology count for tests: ordered maps and sets, no code shared with analyze_topology.
#pragma once

#include <cmath>
#include <cstdint>
#include <map>
#include <set>
#include <vector>

#include "tessera/core/mesh.h"

namespace tessera::testing {

// Independent count with ordered maps (no shared code with analyze_topology).
struct NaiveCount {
  std::uint64_t edges = 0, boundary = 0, nonmanifold = 0, components = 0;
  std::int64_t euler = 0;
  std::map<std::uint32_t, std::uint64_t> degrees;
  double valence_entropy = 0;
};

inline NaiveCount naive(const Mesh& m) {
  NaiveCount n;
  std::map<std::pair<std::uint32_t, std::uint32_t>, std::vector<std::uint32_t>> em;
  std::set<std::uint32_t> used;
  for (std::uint32_t f = 0; f < m.num_faces(); ++f) {
    auto fv = m.face(FaceId(f));
    n.degrees[static_cast<std::uint32_t>(fv.size())]++;
    for (std::size_t k = 0; k < fv.size(); ++k) {
      std::uint32_t a = fv[k].value, b = fv[(k + 1) % fv.size()].value;
      used.insert(a);
      if (a == b) continue;
      em[{std::min(a, b), std::max(a, b)}].push_back(f);
    }
  }
  n.edges = em.size();
  std::map<std::uint32_t, std::set<std::uint32_t>> adj;
  std::map<std::uint32_t, std::uint32_t> val;
  for (auto& [k, fs] : em) {
    if (fs.size() == 1) n.boundary++;
    if (fs.size() > 2) n.nonmanifold++;
    for (auto f : fs) adj[f].insert(fs.begin(), fs.end());
    val[k.first]++;
    val[k.second]++;
  }
  std::vector<bool> seen(m.num_faces(), false);
  for (std::uint32_t f = 0; f < m.num_faces(); ++f) {
    if (seen[f]) continue;
    n.components++;
    std::vector<std::uint32_t> st{f};
    seen[f] = true;
    while (!st.empty()) {
      auto x = st.back();
      st.pop_back();
      for (auto y : adj[x])
        if (!seen[y]) { seen[y] = true; st.push_back(y); }
    }
  }
  n.euler = std::int64_t(used.size()) - std::int64_t(n.edges) + std::int64_t(m.num_faces());
  std::map<std::uint32_t, std::uint64_t> hist;
  for (auto v : used) hist[val[v]]++;
  for (auto [k, c] : hist) {
    const double p = double(c) / double(used.size());
    n.valence_entropy -= p * std::log2(p);
  }
  return n;
}

}  // namespace tessera::testing
