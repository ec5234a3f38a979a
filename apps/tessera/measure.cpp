// tessera measure A B: Metro-class surface distance with certified Hausdorff bounds, optional colour map of A.
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "common.h"
#include "tessera/io/mesh_io.h"
#include "tessera/metric/colormap.h"
#include "tessera/metric/hausdorff.h"

namespace tessera::cli {

namespace {

struct MeasureArgs {
  std::string a, b;
  std::uint64_t samples = 0;
  std::uint64_t seed = 1;
  unsigned threads = 0;
  double tolerance = 1e-4;
  std::string color;
  std::vector<double> range;
  bool json = false;
};

void print_direction(std::FILE* out, const char* name, const metric::DirectionReport& d, double diag) {
  auto pct = [&](double v) { return diag > 0 ? 100.0 * v / diag : 0.0; };
  std::fprintf(out, "%s  max %.6g (%.4f%%)  mean %.6g (%.4f%%)  rms %.6g (%.4f%%)  samples %llu\n", name, d.max,
               pct(d.max), d.mean, pct(d.mean), d.rms, pct(d.rms), static_cast<unsigned long long>(d.samples));
  if (d.bounds_computed)
    std::fprintf(out, "        Hausdorff in [%.6g, %.6g]  (gap %.2e of diagonal%s)\n", d.lower_bound, d.upper_bound,
                 diag > 0 ? (d.upper_bound - d.lower_bound) / diag : 0.0,
                 d.bounds_converged ? "" : ", subdivision budget exhausted");
}

void json_direction(Json& j, const char* key, const metric::DirectionReport& d) {
  j.begin_object(key);
  j.value("max", d.max);
  j.value("mean", d.mean);
  j.value("rms", d.rms);
  j.value("samples", static_cast<unsigned long long>(d.samples));
  j.value("lower_bound", d.lower_bound);
  j.value("upper_bound", d.upper_bound);
  j.end_object();
}

int run_measure(const MeasureArgs& args) {
  const auto t0 = std::chrono::steady_clock::now();
  Result<Mesh> a = read_mesh(args.a);
  if (!a.ok()) return fail("", a.error());  // io messages name the file
  Result<Mesh> b = read_mesh(args.b);
  if (!b.ok()) return fail("", b.error());
  if (Status s = a->validate(); !s.ok()) return fail(args.a, s.error());
  if (Status s = b->validate(); !s.ok()) return fail(args.b, s.error());
  if (a->num_vertices() == 0) return fail(args.a, "mesh has no vertices");
  if (b->num_vertices() == 0) return fail(args.b, "mesh has no vertices");
  if (b->num_faces() == 0) return fail(args.b, "mesh has no faces (the second mesh must be a surface)");
  if (!(args.tolerance >= 0)) return fail("--tolerance", "must be >= 0");
  if (!args.range.empty() && !(args.range[1] > args.range[0]))
    return fail("--range", "HI must be greater than LO");

  const std::size_t a_nv = a->num_vertices(), a_nf = a->num_faces();
  metric::MeasureOptions opt;
  opt.samples = args.samples;
  opt.seed = args.seed;
  opt.threads = args.threads;
  opt.tolerance = args.tolerance;
  opt.vertex_distances = !args.color.empty();
  if (stderr_is_tty())
    std::fprintf(stderr, "measuring %zu + %zu faces...\r", a->num_faces(), b->num_faces());
  Result<metric::HausdorffReport> r = metric::measure_distance(*a, *b, opt);
  if (stderr_is_tty()) std::fprintf(stderr, "%40s\r", "");
  if (!r.ok()) return fail(args.a + " vs " + args.b, r.error());
  const metric::HausdorffReport& rep = *r;

  if (!args.color.empty()) {
    const double lo = args.range.empty() ? 0.0 : args.range[0];
    const double hi = args.range.empty() ? rep.a_to_b.max : args.range[1];
    Mesh colored = std::move(*a);
    metric::apply_quality_colors(colored, rep.a_vertex_distance, lo, hi);
    if (Status s = write_mesh(args.color, colored); !s.ok()) return fail("", s.error());
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  if (args.json) {
    Json j;
    j.begin_object();
    j.value("hausdorff", rep.hausdorff);
    j.value("diagonal", rep.diagonal);
    json_direction(j, "a_to_b", rep.a_to_b);
    json_direction(j, "b_to_a", rep.b_to_a);
    j.value("seconds", seconds);
    j.end_object();
    std::fputs(j.str().c_str(), stdout);
  } else {
    std::printf("A: %s  (%zu vertices, %zu faces)\n", args.a.c_str(), a_nv, a_nf);
    std::printf("B: %s  (%zu vertices, %zu faces)\n", args.b.c_str(), b->num_vertices(), b->num_faces());
    std::printf("diagonal of A's bounding box: %.6g\n", rep.diagonal);
    print_direction(stdout, "A -> B", rep.a_to_b, rep.diagonal);
    print_direction(stdout, "B -> A", rep.b_to_a, rep.diagonal);
    std::printf("Hausdorff distance %.6g (%.4f%% of diagonal)", rep.hausdorff,
                rep.diagonal > 0 ? 100.0 * rep.hausdorff / rep.diagonal : 0.0);
    if (rep.a_to_b.bounds_computed)
      std::printf(", certified in [%.6g, %.6g]", rep.hausdorff_lower, rep.hausdorff_upper);
    std::printf("\n%.3f s\n", seconds);
  }
  return 0;
}

}  // namespace

void add_measure_command(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<MeasureArgs>();
  CLI::App* cmd = app.add_subcommand(
      "measure",
      "Surface distance between meshes A and B (Metro-style sampling of vertices, edges and faces): one-sided "
      "A->B and B->A max / mean / RMS, the symmetric Hausdorff distance, and certified bounds on it.");
  cmd->add_option("A", args->a, "First mesh (may be a point cloud); relative values use its bounding-box diagonal")
      ->required();
  cmd->add_option("B", args->b, "Second mesh (must have faces)")->required();
  cmd->add_option("--samples", args->samples, "Samples per direction (default 10 x faces of the sampled mesh)");
  cmd->add_option("--seed", args->seed, "Sampling seed")->capture_default_str();
  cmd->add_option("--threads", args->threads, "Worker threads (0 = all cores)")->capture_default_str();
  cmd->add_option("--tolerance", args->tolerance,
                  "Certified bound gap U - L relative to A's diagonal (0 = skip the bounds)")
      ->capture_default_str();
  cmd->add_option("--color", args->color, "Write A with per-vertex distance to B as quality + RGB (PLY)");
  cmd->add_option("--range", args->range, "Colour ramp range LO HI (default 0 .. max)")->expected(2);
  cmd->add_flag("--json", args->json, "Machine-readable output");
  cmd->callback([args, &exit_code] { exit_code = run_measure(*args); });
}

}  // namespace tessera::cli
