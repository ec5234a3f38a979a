// bench_measure: timing of tessera's surface distance and a generator of perturbed copies for comparisons.
//
//   bench_measure perturb IN OUT [--amplitude A] [--seed S]
//       writes IN with every vertex moved by a uniform random offset in [-A, A]^3 x (IN's diagonal); A = 1e-3.
//   bench_measure time A B [--samples N] [--threads T] [--tolerance T] [--repeat R]
//       loads both meshes and reports the wall time of loading, of the sampled distance (both directions) and of
//       the certified bounds, and the numbers themselves (best of R runs).
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "tessera/io/mesh_io.h"
#include "tessera/metric/hausdorff.h"

using namespace tessera;

namespace {

double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

const char* arg_value(int argc, char** argv, const char* name, const char* def) {
  for (int i = 0; i + 1 < argc; ++i)
    if (std::strcmp(argv[i], name) == 0) return argv[i + 1];
  return def;
}

int perturb(int argc, char** argv) {
  if (argc < 4) return std::fprintf(stderr, "usage: bench_measure perturb IN OUT [--amplitude A] [--seed S]\n"), 2;
  Result<Mesh> m = read_mesh(argv[2]);
  if (!m.ok()) return std::fprintf(stderr, "%s: %s\n", argv[2], m.error().message.c_str()), 1;
  const double amp = std::atof(arg_value(argc, argv, "--amplitude", "1e-3")) * m->bounding_box().diagonal();
  std::uint64_t s = std::strtoull(arg_value(argc, argv, "--seed", "7"), nullptr, 10) * 0x9e3779b97f4a7c15ull + 1;
  auto uniform = [&] {  // xorshift64*, [-1, 1)
    s ^= s >> 12, s ^= s << 25, s ^= s >> 27;
    return static_cast<double>((s * 0x2545f4914f6cdd1dull) >> 11) * 0x1.0p-52 - 1.0;
  };
  for (Vec3f& p : m->mutable_positions()) {
    p.x = static_cast<float>(p.x + amp * uniform());
    p.y = static_cast<float>(p.y + amp * uniform());
    p.z = static_cast<float>(p.z + amp * uniform());
  }
  if (Status st = write_mesh(argv[3], *m); !st.ok())
    return std::fprintf(stderr, "%s: %s\n", argv[3], st.error().message.c_str()), 1;
  return 0;
}

int time_measure(int argc, char** argv) {
  if (argc < 4) return std::fprintf(stderr, "usage: bench_measure time A B [--samples N] ...\n"), 2;
  const int repeat = std::atoi(arg_value(argc, argv, "--repeat", "3"));
  metric::MeasureOptions opt;
  opt.samples = std::strtoull(arg_value(argc, argv, "--samples", "0"), nullptr, 10);
  opt.threads = static_cast<unsigned>(std::atoi(arg_value(argc, argv, "--threads", "0")));
  const double tol = std::atof(arg_value(argc, argv, "--tolerance", "1e-4"));
  double best_load = 1e30, best_sample = 1e30, best_total = 1e30;
  metric::HausdorffReport rep;
  for (int r = 0; r < repeat; ++r) {
    const double t0 = now();
    Result<Mesh> a = read_mesh(argv[2]);
    Result<Mesh> b = read_mesh(argv[3]);
    if (!a.ok() || !b.ok()) return std::fprintf(stderr, "cannot read the meshes\n"), 1;
    const double t1 = now();
    opt.tolerance = 0;
    Result<metric::HausdorffReport> s = metric::measure_distance(*a, *b, opt);
    const double t2 = now();
    opt.tolerance = tol;
    Result<metric::HausdorffReport> full = metric::measure_distance(*a, *b, opt);
    const double t3 = now();
    if (!s.ok() || !full.ok()) return std::fprintf(stderr, "measure failed\n"), 1;
    rep = *full;
    best_load = std::min(best_load, t1 - t0);
    best_sample = std::min(best_sample, t2 - t1);
    best_total = std::min(best_total, t3 - t2);
  }
  const double d = rep.diagonal;
  std::printf("samples per direction: %llu (A), %llu (B)\n", static_cast<unsigned long long>(rep.a_to_b.samples),
              static_cast<unsigned long long>(rep.b_to_a.samples));
  std::printf("A->B max %.7g mean %.7g rms %.7g  bounds [%.7g, %.7g] gap/diag %.2e subdivisions %llu\n",
              rep.a_to_b.max, rep.a_to_b.mean, rep.a_to_b.rms, rep.a_to_b.lower_bound, rep.a_to_b.upper_bound,
              (rep.a_to_b.upper_bound - rep.a_to_b.lower_bound) / d,
              static_cast<unsigned long long>(rep.a_to_b.bound_subdivisions));
  std::printf("B->A max %.7g mean %.7g rms %.7g  bounds [%.7g, %.7g] gap/diag %.2e subdivisions %llu\n",
              rep.b_to_a.max, rep.b_to_a.mean, rep.b_to_a.rms, rep.b_to_a.lower_bound, rep.b_to_a.upper_bound,
              (rep.b_to_a.upper_bound - rep.b_to_a.lower_bound) / d,
              static_cast<unsigned long long>(rep.b_to_a.bound_subdivisions));
  std::printf("load %.3f s   sampled distance (both directions) %.3f s   sampled + bounds %.3f s\n", best_load,
              best_sample, best_total);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc >= 2 && std::strcmp(argv[1], "perturb") == 0) return perturb(argc, argv);
  if (argc >= 2 && std::strcmp(argv[1], "time") == 0) return time_measure(argc, argv);
  std::fprintf(stderr, "usage: bench_measure perturb IN OUT [--amplitude A] [--seed S]\n"
                       "       bench_measure time A B [--samples N] [--threads T] [--tolerance T] [--repeat R]\n");
  return 2;
}
