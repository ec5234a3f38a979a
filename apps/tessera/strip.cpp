// `tessera strip IN [-o OUT.txt] [--degenerate] [--json]`: GPU-ready generalized triangle strips.
//
// Output text format (docs/strips.md), vertex indices 0-based into IN's vertex list:
//   line 1:  tessera-strips 1 <restart|degenerate> vertices <V> triangles <T> strips <S> indices <N>
//   restart form (default): then one strip per line, indices separated by single spaces; the strips are meant to
//     be concatenated with the primitive-restart index 0xFFFFFFFF between lines (N counts those markers).
//   --degenerate: then exactly one line holding all strips joined by repeated indices (degenerate triangles),
//     drawable as a single GL_TRIANGLE_STRIP without primitive restart.
// Polygons with more than three corners are fanned into triangles first (corner 0 with each later edge).
#include <memory>
#include <string>

#include <fmt/format.h>

#include "common.h"
#include "tessera/codec/strips/stripify.h"
#include "tessera/io/mesh_io.h"

namespace tessera::cli {
namespace {

Mesh fan_triangulate(const Mesh& m) {
  Mesh out;
  out.reserve_vertices(m.num_vertices());
  for (const Vec3f& p : m.positions()) out.add_vertex(p);
  for (std::size_t f = 0; f < m.num_faces(); ++f) {
    const auto face = m.face(FaceId(static_cast<std::uint32_t>(f)));
    for (std::size_t k = 1; k + 1 < face.size(); ++k) out.add_triangle(face[0], face[k], face[k + 1]);
  }
  return out;
}

void append_indices(std::string& out, std::span<const std::uint32_t> idx) {
  for (std::size_t i = 0; i < idx.size(); ++i) {
    if (i) out.push_back(' ');
    out += std::to_string(idx[i]);
  }
  out.push_back('\n');
}

}  // namespace

void add_strip_command(CLI::App& app, int& exit_code) {
  struct Opts {
    std::string in, out;
    bool degenerate = false, json = false;
  };
  auto opts = std::make_shared<Opts>();
  CLI::App* cmd = app.add_subcommand(
      "strip",
      "Cover a mesh with generalized triangle strips (GPU-ready) and report strips, mean length, indices/triangle");
  cmd->add_option("IN", opts->in, "input mesh (.obj .ply .off .stl); polygons are fanned into triangles")
      ->required();
  cmd->add_option("-o,--output", opts->out,
                  "write the strips as text: header line, then one strip per line (restart form; join lines with "
                  "0xFFFFFFFF) or, with --degenerate, one joined strip; - for stdout");
  cmd->add_flag("--degenerate", opts->degenerate,
                "write the single strip joined with degenerate triangles instead of the primitive-restart form");
  cmd->add_flag("--json", opts->json,
                "print strips, mean_length, indices_per_triangle (restart form), indices_per_triangle_degenerate");
  cmd->callback([opts, &exit_code] {
    auto mesh = read_mesh(opts->in);
    if (!mesh.ok()) {
      exit_code = fail("", mesh.error());
      return;
    }
    Mesh tri = mesh->all_triangles() ? std::move(*mesh) : fan_triangulate(*mesh);
    auto strips = strips::stripify(tri);
    if (!strips.ok()) {
      exit_code = fail(opts->in, strips.error());
      return;
    }
    const strips::StripStats st = strips::strip_stats(*strips);
    if (!opts->out.empty()) {
      std::string text = fmt::format("tessera-strips 1 {} vertices {} triangles {} strips {} indices {}\n",
                                     opts->degenerate ? "degenerate" : "restart", tri.num_vertices(), st.triangles,
                                     st.strips, opts->degenerate ? st.degenerate_indices : st.restart_indices);
      if (opts->degenerate) {
        append_indices(text, strips::to_degenerate_form(*strips));
      } else {
        for (std::size_t s = 0; s < strips->num_strips(); ++s) append_indices(text, strips->strip(s));
      }
      if (Status s = write_file_atomic(opts->out, text); !s.ok()) {
        exit_code = fail("", s.error());
        return;
      }
    }
    if (opts->json) {
      Json j;
      j.begin_object()
          .value("strips", st.strips)
          .value("mean_length", st.mean_length)
          .value("indices_per_triangle", st.indices_per_triangle)
          .value("indices_per_triangle_degenerate", st.indices_per_triangle_degenerate)
          .value("triangles", st.triangles)
          .value("swaps", st.swaps)
          .value("dropped_degenerate", st.dropped_degenerate)
          .end_object();
      if (opts->out != "-") std::fputs(j.str().c_str(), stdout);
      else std::fputs(j.str().c_str(), stderr);
    } else {
      std::string msg = fmt::format(
          "{}: {} triangles in {} strips, mean length {:.2f}, {} swaps, {:.3f} indices/triangle (restart), "
          "{:.3f} (degenerate joins)",
          opts->in, st.triangles, st.strips, st.mean_length, st.swaps, st.indices_per_triangle,
          st.indices_per_triangle_degenerate);
      if (st.dropped_degenerate) msg += fmt::format(", {} degenerate input triangles dropped", st.dropped_degenerate);
      msg += '\n';
      std::fputs(msg.c_str(), opts->out == "-" ? stderr : stdout);
    }
    exit_code = 0;
  });
}

}  // namespace tessera::cli
