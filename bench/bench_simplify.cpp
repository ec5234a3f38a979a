// bench_simplify: tessera simplify (QEM edge collapse, codec/progressive/simplify.h) against meshopt_simplify
// (meshoptimizer 0.18) on the dev corpus, side by side at the same face count.
//
// For every triangle mesh of the corpus folder: meshopt_simplify runs first with target_index_count = 3F/ratio and
// no error limit (target_error = 1, i.e. the whole extent; default options, so its borders may collapse only along
// themselves); tessera then runs with target_faces = the face count meshopt actually reached, so both results have
// the same number of faces (within the one face a boundary collapse may leave). Reported: faces, wall and thread
// CPU time (best of --runs each; the CPU time is what the Mtri/s figure uses, being less sensitive to a loaded
// machine), million input triangles per second, whether genus / boundary loops / components / non-manifold
// elements stayed as in the input, and the sampled symmetric Hausdorff distance of each result to the
// original (max, and the mean of the two one-sided means) relative to the original's bounding-box diagonal,
// measured by the metric module (metric::measure_distance, 10 samples per face in each direction).
//
// --subdivide K splits every triangle into 4 (edge midpoints) K times before the run, for a large input from a
// corpus mesh (bunny00 with K = 2: 1.2 M triangles; the new vertices lie on the old faces, so the surface is the
// same); --no-metric skips the Hausdorff measurement (slow at that size).
//
// Usage: bench_simplify [DIR] [--ratio R (default 10)] [--runs N (default 3)] [--meshes a,b] [--csv FILE]
//                       [--subdivide K] [--no-metric]
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <unordered_map>
#include <string>
#include <vector>

#include <meshoptimizer.h>

#include "tessera/codec/progressive/simplify.h"
#include "tessera/core/mesh.h"
#include "tessera/core/topology.h"
#include "tessera/io/mesh_io.h"
#include "tessera/metric/hausdorff.h"

namespace fs = std::filesystem;
using namespace tessera;

namespace {

struct Row {
  std::string mesh, method;
  std::uint64_t in_faces = 0, faces = 0;
  double seconds = 0, cpu_seconds = 0, mtri = 0, h_max = 0, h_mean = 0;
  std::string topology;
};

double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
double cpu_now() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

bool error_of(const Mesh& original, const Mesh& simplified, double& hmax, double& hmean) {
  metric::MeasureOptions mo;
  mo.tolerance = 0;  // sampled distances only
  auto r = metric::measure_distance(original, simplified, mo);
  if (!r.ok()) {
    std::fprintf(stderr, "bench_simplify: metric: %s\n", r.error().message.c_str());
    return false;
  }
  const double d = r->diagonal > 0 ? r->diagonal : 1.0;
  hmax = r->hausdorff / d;
  hmean = 0.5 * (r->a_to_b.mean + r->b_to_a.mean) / d;
  return true;
}

// One 1-to-4 midpoint subdivision of a triangle mesh (shared edges get one midpoint).
Mesh subdivide(const Mesh& m) {
  Mesh out;
  out.reserve_vertices(m.num_vertices() + 3 * m.num_faces() / 2 + 16);
  for (const Vec3f& p : m.positions()) out.add_vertex(p);
  std::unordered_map<std::uint64_t, std::uint32_t> mid;
  mid.reserve(2 * m.num_faces());
  auto midpoint = [&](std::uint32_t a, std::uint32_t b) {
    const std::uint64_t key = (std::uint64_t(std::min(a, b)) << 32) | std::max(a, b);
    auto [it, fresh] = mid.try_emplace(key, static_cast<std::uint32_t>(out.num_vertices()));
    if (fresh) {
      const Vec3f pa = m.positions()[a], pb = m.positions()[b];
      out.add_vertex({0.5f * (pa.x + pb.x), 0.5f * (pa.y + pb.y), 0.5f * (pa.z + pb.z)});
    }
    return it->second;
  };
  out.reserve_faces(4 * m.num_faces(), 12 * m.num_faces());
  for (std::uint32_t f = 0; f < m.num_faces(); ++f) {
    const auto t = m.triangle(FaceId(f));
    const std::uint32_t a = t[0].value, b = t[1].value, c = t[2].value;
    const std::uint32_t ab = midpoint(a, b), bc = midpoint(b, c), ca = midpoint(c, a);
    out.add_triangle(a, ab, ca);
    out.add_triangle(ab, b, bc);
    out.add_triangle(ca, bc, c);
    out.add_triangle(ab, bc, ca);
  }
  return out;
}

// "kept" when genus, boundary loops and components equal the original's, else what changed.
std::string topology_change(const TopologyReport& a, const Mesh& m) {
  auto r = analyze_topology(m);
  if (!r.ok()) return "?";
  std::string s;
  if (r->genus != a.genus) s += "genus " + std::to_string(a.genus) + "->" + std::to_string(r->genus) + " ";
  if (r->boundary_loops != a.boundary_loops)
    s += "loops " + std::to_string(a.boundary_loops) + "->" + std::to_string(r->boundary_loops) + " ";
  if (r->components != a.components)
    s += "parts " + std::to_string(a.components) + "->" + std::to_string(r->components) + " ";
  if (r->nonmanifold_edges + r->nonmanifold_vertices != a.nonmanifold_edges + a.nonmanifold_vertices)
    s += "non-manifold " + std::to_string(a.nonmanifold_edges + a.nonmanifold_vertices) + "->" +
         std::to_string(r->nonmanifold_edges + r->nonmanifold_vertices) + " ";
  if (s.empty()) return "kept";
  s.pop_back();
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  std::string dir = TESSERA_DATA_DIR, csv;
  double ratio = 10;
  int runs = 3, subdivisions = 0;
  bool metric = true;
  std::set<std::string> only;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "bench_simplify: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--ratio") ratio = std::atof(next().c_str());
    else if (a == "--runs") runs = std::max(1, std::atoi(next().c_str()));
    else if (a == "--csv") csv = next();
    else if (a == "--subdivide") subdivisions = std::max(0, std::atoi(next().c_str()));
    else if (a == "--no-metric") metric = false;
    else if (a == "--meshes") {
      std::stringstream ss(next());
      for (std::string m; std::getline(ss, m, ',');) only.insert(m);
    } else if (!a.empty() && a[0] != '-') dir = a;
    else {
      std::fprintf(stderr, "usage: bench_simplify [DIR] [--ratio R] [--runs N] [--meshes a,b] [--csv FILE] "
                           "[--subdivide K] [--no-metric]\n");
      return 2;
    }
  }
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".off" || e.path().extension() == ".ply" || e.path().extension() == ".obj")
      if (only.empty() || only.count(e.path().stem().string())) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  if (files.empty()) {
    std::fprintf(stderr, "bench_simplify: no meshes in %s\n", dir.c_str());
    return 1;
  }
  std::vector<Row> rows;
  for (const fs::path& p : files) {
    auto m = read_mesh(p.string());
    if (!m.ok()) {
      std::fprintf(stderr, "bench_simplify: %s\n", m.error().message.c_str());
      continue;
    }
    if (!m->all_triangles()) {
      std::fprintf(stderr, "bench_simplify: %s: not a triangle mesh, skipped\n", p.string().c_str());
      continue;
    }
    for (int k = 0; k < subdivisions; ++k) *m = subdivide(*m);
    const Mesh& mesh = *m;
    auto in_topo = analyze_topology(mesh);
    if (!in_topo.ok()) continue;
    const std::string name = p.stem().string() + (subdivisions ? "-sub" + std::to_string(subdivisions) : "");
    const std::uint64_t F = mesh.num_faces();
    const std::size_t target_idx = 3 * static_cast<std::size_t>(double(F) / ratio);
    std::vector<unsigned> idx(mesh.num_corners());
    for (std::size_t i = 0; i < idx.size(); ++i) idx[i] = mesh.indices()[i].value;
    const float* vp = &mesh.positions()[0].x;

    // meshoptimizer
    std::vector<unsigned> dst(idx.size());
    std::size_t n_idx = 0;
    double best = std::numeric_limits<double>::infinity(), best_cpu = best;
    for (int r = 0; r < runs; ++r) {
      const double t0 = now(), c0 = cpu_now();
      float err = 0;
      n_idx = meshopt_simplify(dst.data(), idx.data(), idx.size(), vp, mesh.num_vertices(), sizeof(Vec3f), target_idx,
                               1.0f, 0, &err);
      best = std::min(best, now() - t0);
      best_cpu = std::min(best_cpu, cpu_now() - c0);
    }
    Mesh mo;
    for (std::size_t v = 0; v < mesh.num_vertices(); ++v) mo.add_vertex(mesh.positions()[v]);
    for (std::size_t i = 0; i + 2 < n_idx; i += 3) mo.add_triangle(dst[i], dst[i + 1], dst[i + 2]);
    Row rm{name, "meshopt_simplify", F, mo.num_faces(), best, best_cpu, double(F) / best_cpu * 1e-6, 0, 0, {}};
    if (metric) error_of(mesh, mo, rm.h_max, rm.h_mean);
    rm.topology = topology_change(*in_topo, mo);

    // tessera, at meshopt's face count
    SimplifyOptions so;
    so.target_faces = mo.num_faces();
    Mesh out;
    best = best_cpu = std::numeric_limits<double>::infinity();
    for (int r = 0; r < runs; ++r) {
      const double t0 = now(), c0 = cpu_now();
      auto s = simplify(mesh, so, nullptr);
      best = std::min(best, now() - t0);
      best_cpu = std::min(best_cpu, cpu_now() - c0);
      if (!s.ok()) {
        std::fprintf(stderr, "bench_simplify: %s: %s\n", name.c_str(), s.error().message.c_str());
        break;
      }
      out = std::move(s).value();
    }
    Row rt{name, "tessera", F, out.num_faces(), best, best_cpu, double(F) / best_cpu * 1e-6, 0, 0, {}};
    if (metric) error_of(mesh, out, rt.h_max, rt.h_mean);
    rt.topology = topology_change(*in_topo, out);
    rows.push_back(rt);
    rows.push_back(rm);
    std::fprintf(stderr, "%s done\n", name.c_str());
  }
  std::printf("Simplification to 1/%g of the faces (Hausdorff relative to the bbox diagonal, sampled both ways)\n\n",
              ratio);
  std::printf("| mesh | input faces | method | faces | wall ms | cpu ms | Mtri/s (cpu) | Hausdorff max | Hausdorff mean | topology |\n");
  std::printf("|---|---:|---|---:|---:|---:|---:|---:|---:|---|\n");
  for (const Row& r : rows)
    std::printf("| %s | %llu | %s | %llu | %.1f | %.1f | %.2f | %.3e | %.3e | %s |\n", r.mesh.c_str(),
                static_cast<unsigned long long>(r.in_faces), r.method.c_str(), static_cast<unsigned long long>(r.faces),
                1e3 * r.seconds, 1e3 * r.cpu_seconds, r.mtri, r.h_max, r.h_mean, r.topology.c_str());
  if (!csv.empty()) {
    std::ofstream o(csv);
    o << "mesh,input_faces,method,faces,seconds,cpu_seconds,mtri_per_s_cpu,hausdorff_max_rel,hausdorff_mean_rel,topology\n";
    for (const Row& r : rows)
      o << r.mesh << ',' << r.in_faces << ',' << r.method << ',' << r.faces << ',' << r.seconds << ',' << r.cpu_seconds << ',' << r.mtri
        << ',' << r.h_max << ',' << r.h_mean << ',' << r.topology << '\n';
  }
  return 0;
}
