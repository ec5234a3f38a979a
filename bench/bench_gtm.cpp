// bench_gtm: Deering generalized-triangle-mesh connectivity on a corpus: strips, buffer / global references,
// pushes, Deering's fixed-width bits and our range-coded bits per vertex, for the default options or a grid of
// (strip_triangles, push_window, refresh_depth) settings with --sweep.
// Columns: RM = replace-middle codes, bufref / adjref / global = mesh-buffer, adjacency and global references.
//
// Usage: bench_gtm [DIR] [--sweep]
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "tessera/codec/gtm/gtm.h"
#include "tessera/io/mesh_io.h"

int main(int argc, char** argv) {
  std::string dir = TESSERA_DATA_DIR;
  bool sweep = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--sweep") sweep = true;
    else dir = a;
  }
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (e.path().extension() == ".off" || e.path().extension() == ".obj" || e.path().extension() == ".ply")
      files.push_back(e.path());
  std::sort(files.begin(), files.end());
  std::vector<tessera::Mesh> meshes;
  std::vector<std::string> names;
  for (const auto& f : files) {
    auto m = tessera::read_mesh(f.string());
    if (!m.ok() || !m->all_triangles()) continue;
    meshes.push_back(std::move(*m));
    names.push_back(f.stem().string());
  }
  std::vector<tessera::gtm::GtmOptions> grid;
  if (sweep) {
    for (std::uint32_t L : {0u, 16u, 32u, 64u})
      for (std::uint32_t w : {0u, 10u, 20u, 40u})
        for (std::uint32_t r : {8u, 12u, 16u}) grid.push_back({L, w, r, 4});
  } else {
    grid.push_back({});
  }
  for (const auto& o : grid) {
    double sum = 0;
    if (!sweep)
      std::printf("%-22s %8s %8s %7s %8s %8s %8s %8s %8s %9s %9s\n", "mesh", "vertices", "tris", "strips", "RM",
                  "bufref", "adjref", "global", "pushes", "deering", "coded");
    for (std::size_t i = 0; i < meshes.size(); ++i) {
      auto p = tessera::gtm::build_gtm(meshes[i], o);
      if (!p.ok()) return 1;
      const auto s = tessera::gtm::gtm_stats(*p);
      const double v = double(std::max<std::uint64_t>(1, s.vertices));
      sum += double(s.coded_bits) / v;
      if (!sweep)
        std::printf("%-22s %8llu %8llu %7llu %8llu %8llu %8llu %8llu %8llu %9.2f %9.2f\n", names[i].c_str(),
                    (unsigned long long)s.vertices, (unsigned long long)s.triangles, (unsigned long long)s.strips,
                    (unsigned long long)s.replace_middle, (unsigned long long)s.buffer_refs,
                    (unsigned long long)s.adjacent_refs, (unsigned long long)s.global_refs, (unsigned long long)s.pushes, double(s.deering_bits) / v,
                    double(s.coded_bits) / v);
    }
    std::printf("strip_triangles %u push_window %u refresh_depth %u: mean coded %.3f bits/vertex\n",
                o.strip_triangles, o.push_window, o.refresh_depth, sum / double(meshes.size()));
  }
  return 0;
}
