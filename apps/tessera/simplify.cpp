// `tessera simplify IN -o OUT (--ratio R | --faces N | --max-error E) [--json]`: quadric-error-metric edge
// collapse (codec/progressive/simplify.h) keeping topology, boundaries and orientation.
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include <fmt/format.h>

#include "common.h"
#include "tessera/codec/progressive/simplify.h"
#include "tessera/io/mesh_io.h"

namespace tessera::cli {

void add_simplify_command(CLI::App& app, int& exit_code) {
  struct Opts {
    std::string in, out;
    double ratio = -1, max_error = -1, boundary_weight = SimplifyOptions{}.boundary_weight;
    long long faces = -1;
    bool json = false;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* cmd = app.add_subcommand(
      "simplify", "Simplify a triangle mesh by quadric error metrics (topology and boundaries preserved)");
  cmd->add_option("IN", o->in, "input mesh (.obj .ply .off .stl)")->required();
  cmd->add_option("-o,--output", o->out, "output mesh (.obj .ply .off .stl)")->required();
  auto* r = cmd->add_option("--ratio", o->ratio, "fraction of the faces to keep, in (0, 1]");
  auto* f = cmd->add_option("--faces", o->faces, "target face count (stops at N or N-1 faces)");
  auto* e = cmd->add_option("--max-error", o->max_error,
                            "largest quadric error allowed, as a fraction of the bounding-box diagonal");
  r->excludes(f)->excludes(e);
  f->excludes(e);
  cmd->add_option("--boundary-weight", o->boundary_weight, "weight of the boundary penalty planes")
      ->capture_default_str();
  cmd->add_flag("--json", o->json, "print counts, time and error as JSON on stdout");
  cmd->callback([o, &exit_code] {
    if (o->ratio < 0 && o->faces < 0 && o->max_error < 0) {
      exit_code = fail(o->in, "simplify needs one of --ratio, --faces or --max-error");
      return;
    }
    if (o->ratio >= 0 && !(o->ratio > 0 && o->ratio <= 1)) {
      exit_code = fail(o->in, fmt::format("--ratio {} is not in (0, 1]", o->ratio));
      return;
    }
    if (o->max_error >= 0 && !(o->max_error > 0 && std::isfinite(o->max_error))) {
      exit_code = fail(o->in, "--max-error must be a positive number");
      return;
    }
    auto mesh = read_mesh(o->in);
    if (!mesh.ok()) {
      exit_code = fail("", mesh.error());
      return;
    }
    SimplifyOptions so;
    so.boundary_weight = o->boundary_weight;
    const double diag = mesh->bounding_box().diagonal();
    if (o->faces >= 0) so.target_faces = static_cast<std::uint64_t>(o->faces);
    if (o->ratio > 0) so.target_faces = static_cast<std::uint64_t>(std::llround(o->ratio * double(mesh->num_faces())));
    if (o->max_error > 0) {
      so.max_error = o->max_error * (diag > 0 ? diag : 1.0);
      so.target_faces = 0;
    }
    SimplifyStats st;
    auto out = simplify(*mesh, so, &st);
    if (!out.ok()) {
      exit_code = fail(o->in, out.error());
      return;
    }
    if (st.triangulated_faces > 0)
      std::fprintf(stderr, "tessera: %s: note: %llu polygons with more than 3 sides were fan-triangulated\n",
                   o->in.c_str(), static_cast<unsigned long long>(st.triangulated_faces));
    if (Status s = write_mesh(o->out, *out); !s.ok()) {
      exit_code = fail("", s.error());
      return;
    }
    const double mtri = st.seconds > 0 ? double(st.input_faces) / st.seconds * 1e-6 : 0.0;
    if (o->json) {
      Json j;
      j.begin_object();
      j.value("input", o->in).value("output", o->out);
      j.value("input_vertices", st.input_vertices).value("input_faces", st.input_faces);
      j.value("output_vertices", st.output_vertices).value("output_faces", st.output_faces);
      j.value("target_faces", so.target_faces);
      j.value("collapses", st.collapses).value("triangulated_faces", st.triangulated_faces);
      j.value("rejected_link", st.rejected_link).value("rejected_flip", st.rejected_flip);
      j.value("locked_vertices", st.locked_vertices);
      if (so.max_error > 0) {
        j.value("max_error", so.max_error).value("max_collapse_error", st.max_collapse_error);
        j.value("max_collapse_error_rel", diag > 0 ? st.max_collapse_error / diag : 0.0);
      }
      j.value("seconds", st.seconds).value("mtri_per_s", mtri);
      j.end_object();
      std::fputs(j.str().c_str(), stdout);
      std::fputc('\n', stdout);
    } else {
      std::printf("%s: %llu -> %llu faces, %llu -> %llu vertices in %.3f s (%.2f Mtri/s)\n", o->in.c_str(),
                  static_cast<unsigned long long>(st.input_faces), static_cast<unsigned long long>(st.output_faces),
                  static_cast<unsigned long long>(st.input_vertices),
                  static_cast<unsigned long long>(st.output_vertices), st.seconds, mtri);
    }
    exit_code = 0;
  });
}

}  // namespace tessera::cli
