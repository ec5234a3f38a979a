// The table of docs/guided.md: per mesh the valence entropy E_V, the Edgebreaker codec's connectivity bits per
// vertex, and for both modes of `--codec guided` the document's E_G, the real connectivity bits per vertex, the
// share of code 0, and encode / decode speed (process CPU time, best of 3, one thread, guided coder only: no
// file I/O, no topology report). Usage: bench_guided DATA_DIR (the dev corpus, e.g. build/data).
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>

#include "tessera/codec/codec.h"
#include "tessera/codec/guided/guided.h"
#include "tessera/codec/quantization.h"
#include "tessera/core/generators.h"
#include "tessera/core/topology.h"
#include "tessera/io/mesh_io.h"

using namespace tessera;

namespace {

double cpu_seconds() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double extra(const EncodeStats& s, const char* key) {
  for (const auto& [k, v] : s.extra)
    if (k == key) return v;
  return -1;
}

std::span<const std::uint8_t> view(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: bench_guided DATA_DIR\n");
    return 2;
  }
  const std::string dir = argv[1];
  const char* corpus[] = {"bunny00",
                          "fandisk",
                          "mannequin-devil",
                          "elephant-with-holes",
                          "bones",
                          "cheese",
                          "knot1",
                          "horizons",
                          "mushroom",
                          "cow",
                          "camel"};
  double tot_eb = 0, tot[2] = {0, 0};
  std::printf(
      "| mesh | V | F | E_V | Edgebreaker | I: E_G | I: bits | I: code 0 | P: E_G | P: bits | P: code 0 |"
      " I enc / dec Mtri/s | P enc / dec Mtri/s |\n");
  std::printf("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  for (int i = -2; i < static_cast<int>(std::size(corpus)); ++i) {
    Mesh m;
    std::string name;
    if (i < 0) {
      m = gen::icosphere(i == -2 ? 3 : 5);
      name = i == -2 ? "icosphere(3)" : "icosphere(5)";
    } else {
      name = corpus[i];
      auto r = read_mesh(dir + "/" + name + ".off");
      if (!r.ok()) {
        std::fprintf(stderr, "%s: %s\n", name.c_str(), r.error().message.c_str());
        return 1;
      }
      m = std::move(*r);
    }
    const double nv = static_cast<double>(m.num_vertices()), nf = static_cast<double>(m.num_faces());
    EncodeStats eb;
    if (!encode_mesh(m, {}, &eb).ok()) return 1;
    double r[2][5];
    for (int pf = 0; pf < 2; ++pf) {
      EncodeOptions o;
      o.codec = CodecId::kGuided;
      o.guided_positions_first = pf != 0;
      EncodeStats st;
      if (!encode_mesh(m, o, &st).ok()) return 1;
      r[pf][0] = extra(st, "E_G");
      r[pf][1] = extra(st, "connectivity_bits_per_vertex");
      r[pf][2] = extra(st, "share_of_code_0");
      if (i >= 0) tot[pf] += static_cast<double>(st.connectivity_bits);
      const auto q = codec::Quantizer::fit(m.positions(), 12);
      codec::guided::Options go;
      go.positions_first = pf != 0;
      double best_e = 1e30, best_d = 1e30;
      for (int t = 0; t < 3; ++t) {
        double t0 = cpu_seconds();
        auto s = codec::guided::encode(m, q, go);
        best_e = std::min(best_e, cpu_seconds() - t0);
        if (!s.ok()) return 1;
        t0 = cpu_seconds();
        auto d = codec::guided::decode(view(s->connectivity), view(s->geometry), q, m.num_vertices(), m.num_faces());
        best_d = std::min(best_d, cpu_seconds() - t0);
        if (!d.ok()) {
          std::fprintf(stderr, "%s: %s\n", name.c_str(), d.error().message.c_str());
          return 1;
        }
      }
      r[pf][3] = nf / best_e / 1e6;
      r[pf][4] = nf / best_d / 1e6;
    }
    if (i >= 0) tot_eb += static_cast<double>(eb.connectivity_bits);
    auto topo = analyze_topology(m);
    std::printf(
        "| %s | %zu | %zu | %.3f | %.3f | %.3f | %.3f | %.1f%% | %.3f | %.3f | %.1f%% | %.2f / %.2f | %.2f / %.2f |\n",
        name.c_str(), m.num_vertices(), m.num_faces(), topo.ok() ? topo->valence_entropy : 0.0,
        static_cast<double>(eb.connectivity_bits) / nv, r[0][0], r[0][1], 100 * r[0][2], r[1][0], r[1][1],
        100 * r[1][2], r[0][3], r[0][4], r[1][3], r[1][4]);
    std::fflush(stdout);
  }
  std::printf(
      "\ncorpus total connectivity bits: Edgebreaker %.0f, guided interleaved %.0f (%.1f%%), "
      "positions-first %.0f (%.1f%%)\n",
      tot_eb, tot[0], 100 * tot[0] / tot_eb, tot[1], 100 * tot[1] / tot_eb);
  return 0;
}
