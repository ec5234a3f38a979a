// bench_shelling: the shelling-order connectivity coder on a corpus (docs/shelling.md). Per mesh: codes by kind,
// escapes / restarts / seeds, the paper's raw cost (2 bits per code) and our range-coded cost in bits per vertex
// for the context models and the two edge orders, Edgebreaker's connectivity for comparison, and the coder's
// encode / decode time (connectivity only, best of 3).
//
// Usage: bench_shelling [DIR]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "tessera/codec/codec.h"
#include "tessera/codec/shelling/shelling.h"
#include "tessera/core/topology.h"
#include "tessera/io/mesh_io.h"

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

}  // namespace

int main(int argc, char** argv) {
  using namespace tessera;
  const std::string dir = argc > 1 ? argv[1] : TESSERA_DATA_DIR;
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (e.path().extension() == ".off" || e.path().extension() == ".obj" || e.path().extension() == ".ply")
      files.push_back(e.path());
  std::sort(files.begin(), files.end());
  std::printf("| mesh | V | F | genus | holes | codes | SKIP | escapes | restarts | seeds | raw 2-bit b/v | "
              "raw FIFO b/v | ctx0 b/v | ctx1 b/v | **coded b/v** | FIFO coded b/v | edgebreaker b/v | "
              "enc ms | dec ms |\n");
  std::printf("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  for (const auto& f : files) {
    auto m = read_mesh(f.string());
    if (!m.ok() || !m->all_triangles()) continue;
    const auto topo = analyze_topology(*m);
    if (!topo.ok()) continue;
    const double v = double(std::max<std::size_t>(1, m->num_vertices()));
    auto coded = [&](int context, bool fifo) {
      shelling::ShellingOptions o;
      o.context = context;
      o.fifo = fifo;
      return shelling::encode_shelling(*m, o);
    };
    auto lifo = coded(2, false);
    auto fifo = coded(2, true);
    auto c0 = coded(0, false);
    auto c1 = coded(1, false);
    if (!lifo.ok() || !fifo.ok() || !c0.ok() || !c1.ok()) return 1;
    double enc_s = 1e9, dec_s = 1e9;
    const auto* bytes = reinterpret_cast<const std::uint8_t*>(lifo->bytes.data());
    for (int r = 0; r < 3; ++r) {
      auto t0 = Clock::now();
      auto e = shelling::encode_shelling(*m);
      enc_s = std::min(enc_s, seconds_since(t0));
      t0 = Clock::now();
      auto d = shelling::decode_shelling({bytes, lifo->bytes.size()}, m->num_faces(), m->num_vertices());
      dec_s = std::min(dec_s, seconds_since(t0));
      if (!e.ok() || !d.ok()) return 1;
    }
    EncodeStats eb;
    if (!encode_mesh(*m, {}, &eb).ok()) return 1;
    const auto& s = lifo->stats;
    std::printf("| %s | %zu | %zu | %lld | %llu | %llu | %llu | %llu | %llu | %llu | %.2f | %.2f | %.2f | %.2f | "
                "**%.2f** | %.2f | %.2f | %.1f | %.1f |\n",
                f.stem().string().c_str(), m->num_vertices(), m->num_faces(), (long long)topo->genus,
                (unsigned long long)topo->boundary_loops, (unsigned long long)s.codes, (unsigned long long)s.skip,
                (unsigned long long)s.escapes, (unsigned long long)s.restarts, (unsigned long long)s.seeds,
                2.0 * double(s.codes) / v, 2.0 * double(fifo->stats.codes) / v, double(c0->stats.coded_bits) / v,
                double(c1->stats.coded_bits) / v, double(s.coded_bits) / v, double(fifo->stats.coded_bits) / v,
                double(eb.connectivity_bits) / v, 1e3 * enc_s, 1e3 * dec_s);
  }
  return 0;
}
