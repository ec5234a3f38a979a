// bench_strips: tessera's stripifier against meshoptimizer's meshopt_stripify (0.18), side by side.
//
// For every .off/.obj/.ply/.stl mesh of a folder (default TESSERA_DATA_DIR): strips, mean strip length and
// indices per triangle in both GPU forms (primitive restart 0xFFFFFFFF; degenerate-triangle joins), for
//   tessera        strips::stripify (generalized strips with swaps), and
//   meshopt        meshopt_stripify on the file's triangle order, and
//   meshopt+vcache meshopt_stripify after meshopt_optimizeVertexCache (what its documentation asks for).
// Every output is expanded back to triangles and checked against the input (orientation kept), and the best of
// three runs' wall time is shown in million triangles per second.
//
// Usage: bench_strips [DIR] [--csv FILE]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <meshoptimizer.h>

#include "tessera/codec/strips/stripify.h"
#include "tessera/io/mesh_io.h"

namespace {

using Clock = std::chrono::steady_clock;

struct Row {
  std::string mesh, method;
  std::uint64_t triangles = 0, strips = 0;
  double ipt_restart = 0, ipt_degenerate = 0, mtris = 0;
  bool valid = false;
};

template <class F>
double best_seconds(F&& f) {
  double best = 1e300;
  for (int i = 0; i < 3; ++i) {
    const auto t0 = Clock::now();
    f();
    best = std::min(best, std::chrono::duration<double>(Clock::now() - t0).count());
  }
  return best;
}

std::uint64_t count_restart_strips(const std::vector<unsigned>& idx) {
  if (idx.empty()) return 0;
  return 1 + static_cast<std::uint64_t>(std::count(idx.begin(), idx.end(), tessera::strips::kRestartIndex));
}

}  // namespace

int main(int argc, char** argv) {
  std::string dir = TESSERA_DATA_DIR, csv;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--csv" && i + 1 < argc) csv = argv[++i];
    else dir = a;
  }
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    const auto ext = e.path().extension().string();
    if (ext == ".off" || ext == ".obj" || ext == ".ply" || ext == ".stl") files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  std::vector<Row> rows;
  for (const auto& path : files) {
    auto mesh = tessera::read_mesh(path.string());
    if (!mesh.ok() || !mesh->all_triangles()) {
      std::fprintf(stderr, "skip %s\n", path.string().c_str());
      continue;
    }
    const std::string name = path.stem().string();
    const std::size_t nt = mesh->num_faces(), nv = mesh->num_vertices();
    // tessera
    {
      tessera::Result<tessera::strips::Strips> s = tessera::strips::Strips{};
      const double sec = best_seconds([&] { s = tessera::strips::stripify(*mesh); });
      if (!s.ok()) return 1;
      const auto st = tessera::strips::strip_stats(*s);
      Row r{name, "tessera", st.triangles, st.strips, st.indices_per_triangle, st.indices_per_triangle_degenerate,
            double(nt) / sec * 1e-6, false};
      r.valid = tessera::strips::validate_strips(*mesh, tessera::strips::to_restart_form(*s), true).ok() &&
                tessera::strips::validate_strips(*mesh, tessera::strips::to_degenerate_form(*s), false).ok();
      rows.push_back(r);
    }
    // meshoptimizer
    std::vector<unsigned> list(3 * nt);
    for (std::size_t i = 0; i < 3 * nt; ++i) list[i] = mesh->indices()[i].value;
    std::vector<unsigned> vcache(3 * nt);
    meshopt_optimizeVertexCache(vcache.data(), list.data(), list.size(), nv);
    for (int pass = 0; pass < 2; ++pass) {
      const std::vector<unsigned>& in = pass ? vcache : list;
      std::vector<unsigned> out(meshopt_stripifyBound(in.size()));
      std::size_t n_restart = 0, n_degen = 0;
      const double sec =
          best_seconds([&] { n_restart = meshopt_stripify(out.data(), in.data(), in.size(), nv, ~0u); });
      std::vector<unsigned> restart(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(n_restart));
      n_degen = meshopt_stripify(out.data(), in.data(), in.size(), nv, 0u);
      std::vector<unsigned> degen(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(n_degen));
      Row r{name, pass ? "meshopt+vcache" : "meshopt", nt, count_restart_strips(restart), double(n_restart) / double(nt),
            double(n_degen) / double(nt), double(nt) / sec * 1e-6, false};
      r.valid = tessera::strips::validate_strips(*mesh, restart, true).ok() &&
                tessera::strips::validate_strips(*mesh, degen, false).ok();
      rows.push_back(r);
    }
  }
  std::printf("%-22s %-15s %9s %8s %8s %10s %10s %8s %6s\n", "mesh", "method", "triangles", "strips", "mean_len",
              "ipt_restart", "ipt_degen", "Mtri/s", "valid");
  double sum[3][2] = {};
  int count[3] = {};
  for (const Row& r : rows) {
    std::printf("%-22s %-15s %9llu %8llu %8.2f %10.3f %10.3f %8.2f %6s\n", r.mesh.c_str(), r.method.c_str(),
                static_cast<unsigned long long>(r.triangles), static_cast<unsigned long long>(r.strips),
                r.strips ? double(r.triangles) / double(r.strips) : 0.0, r.ipt_restart, r.ipt_degenerate, r.mtris,
                r.valid ? "yes" : "NO");
    const int k = r.method == "tessera" ? 0 : r.method == "meshopt" ? 1 : 2;
    sum[k][0] += r.ipt_restart;
    sum[k][1] += r.ipt_degenerate;
    ++count[k];
  }
  const char* names[3] = {"tessera", "meshopt", "meshopt+vcache"};
  for (int k = 0; k < 3; ++k)
    if (count[k])
      std::printf("%-22s %-15s %9s %8s %8s %10.3f %10.3f\n", "(mean over meshes)", names[k], "", "", "",
                  sum[k][0] / count[k], sum[k][1] / count[k]);
  if (!csv.empty()) {
    FILE* f = std::fopen(csv.c_str(), "w");
    if (!f) return 1;
    std::fprintf(f, "mesh,method,triangles,strips,indices_per_triangle,indices_per_triangle_degenerate,mtris_per_s,valid\n");
    for (const Row& r : rows)
      std::fprintf(f, "%s,%s,%llu,%llu,%.4f,%.4f,%.3f,%d\n", r.mesh.c_str(), r.method.c_str(),
                   static_cast<unsigned long long>(r.triangles), static_cast<unsigned long long>(r.strips),
                   r.ipt_restart, r.ipt_degenerate, r.mtris, r.valid ? 1 : 0);
    std::fclose(f);
  }
  for (const Row& r : rows)
    if (!r.valid) return 2;
  return 0;
}
