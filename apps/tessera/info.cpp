// `tessera info FILE [--json]`: topology analysis and the seed's storage costs.
#include <cstdio>
#include <string>

#include <fmt/format.h>

#include "common.h"
#include "tessera/core/topology.h"
#include "tessera/io/mesh_io.h"

namespace tessera::cli {
namespace {

std::string human_bits(std::uint64_t bits) {
  const double bytes = double(bits) / 8.0;
  if (bytes >= 1024.0 * 1024.0) return fmt::format("{:.2f} MiB", bytes / (1024.0 * 1024.0));
  if (bytes >= 1024.0) return fmt::format("{:.1f} KiB", bytes / 1024.0);
  return fmt::format("{:.0f} B", bytes);
}

void print_json(const TopologyReport& r) {
  Json j;
  j.begin_object();
  j.value("vertices", r.vertices).value("used_vertices", r.used_vertices).value("faces", r.faces);
  j.value("edges", r.edges).value("boundary_edges", r.boundary_edges).value("boundary_loops", r.boundary_loops);
  j.value("components", r.components).value("nonmanifold_edges", r.nonmanifold_edges);
  j.value("nonmanifold_vertices", r.nonmanifold_vertices).value("euler", static_cast<long long>(r.euler));
  j.value("genus", static_cast<long long>(r.genus)).value("orientable", r.orientable);
  j.value("degenerate_faces", r.degenerate_faces).value("duplicate_faces", r.duplicate_faces);
  j.begin_object("face_degrees");
  for (auto [d, n] : r.face_degrees) j.value(std::to_string(d), n);
  j.end_object();
  j.value("valence_entropy", r.valence_entropy);
  j.begin_object("bbox");
  j.begin_array("min");
  for (int k = 0; k < 3; ++k) j.value("", double(r.bbox.min[k]));
  j.end_array();
  j.begin_array("max");
  for (int k = 0; k < 3; ++k) j.value("", double(r.bbox.max[k]));
  j.end_array();
  j.value("diagonal", r.bbox.diagonal());
  j.end_object();
  j.begin_object("storage_bits");
  j.value("triangle_list", r.storage.triangle_list).value("indexed", r.storage.indexed);
  j.value("indexed_adjacency", r.storage.indexed_adjacency);
  j.end_object();
  j.end_object();
  std::fputs(j.str().c_str(), stdout);
}

void print_human(const std::string& path, const TopologyReport& r) {
  std::string degrees;
  for (auto [d, n] : r.face_degrees) degrees += fmt::format("{}{}-gons: {}", degrees.empty() ? "" : ", ", d, n);
  if (degrees.empty()) degrees = "none";
  std::string out;
  out += fmt::format("{}\n", path);
  out += fmt::format("  vertices        {} ({} used)\n", r.vertices, r.used_vertices);
  out += fmt::format("  faces           {} ({})\n", r.faces, degrees);
  out += fmt::format("  edges           {} ({} boundary in {} loop{}, {} non-manifold)\n", r.edges, r.boundary_edges,
                     r.boundary_loops, r.boundary_loops == 1 ? "" : "s", r.nonmanifold_edges);
  out += fmt::format("  components      {}\n", r.components);
  out += fmt::format("  manifold        {}", r.nonmanifold_edges == 0 && r.nonmanifold_vertices == 0 ? "yes" : "no");
  if (r.nonmanifold_vertices) out += fmt::format(" ({} non-manifold vertices)", r.nonmanifold_vertices);
  out += '\n';
  out += fmt::format("  orientable      {}", r.orientable ? "yes" : "no");
  if (r.inconsistent_edges) out += fmt::format(" ({} inconsistently oriented edges)", r.inconsistent_edges);
  out += '\n';
  out += fmt::format("  euler           {}   genus {}\n", r.euler, r.genus);
  if (r.component_info.size() > 1) {
    out += "  largest parts  ";
    for (std::size_t i = 0; i < r.component_info.size() && i < 4; ++i) {
      const auto& c = r.component_info[i];
      out += fmt::format(" [{} faces, chi {}, {} loops{}]", c.faces, c.euler, c.boundary_loops,
                         c.genus >= 0 ? fmt::format(", genus {}", c.genus) : std::string());
    }
    if (r.component_info.size() > 4) out += fmt::format(" ... {} more", r.component_info.size() - 4);
    out += '\n';
  }
  out += fmt::format("  degenerate      {} faces, {} duplicate faces\n", r.degenerate_faces, r.duplicate_faces);
  std::string vals;
  int shown = 0;
  for (auto [k, n] : r.valences) {
    if (r.used_vertices && double(n) / double(r.used_vertices) < 0.01) continue;
    vals += fmt::format("{}{}:{:.1f}%", shown++ ? " " : "", k, 100.0 * double(n) / double(r.used_vertices));
  }
  out += fmt::format("  valence         entropy {:.3f} bits/vertex   ({})\n", r.valence_entropy, vals);
  out += fmt::format("  bbox            [{:g} {:g} {:g}] .. [{:g} {:g} {:g}]  diagonal {:g}\n", r.bbox.min.x,
                     r.bbox.min.y, r.bbox.min.z, r.bbox.max.x, r.bbox.max.y, r.bbox.max.z, r.bbox.diagonal());
  const double n = r.vertices ? double(r.vertices) : 1.0;
  out += "  storage (seed 000, 32-bit floats):\n";
  out += fmt::format("    triangle list            {:>12} bits  {:>10}  {:6.1f} bits/vertex\n", r.storage.triangle_list,
                     human_bits(r.storage.triangle_list), double(r.storage.triangle_list) / n);
  out += fmt::format("    indexed                  {:>12} bits  {:>10}  {:6.1f} bits/vertex\n", r.storage.indexed,
                     human_bits(r.storage.indexed), double(r.storage.indexed) / n);
  out += fmt::format("    indexed + adjacencies    {:>12} bits  {:>10}  {:6.1f} bits/vertex\n",
                     r.storage.indexed_adjacency, human_bits(r.storage.indexed_adjacency),
                     double(r.storage.indexed_adjacency) / n);
  std::fputs(out.c_str(), stdout);
}

}  // namespace

void add_info_command(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand("info", "Topology report and storage cost of a mesh");
  auto path = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  cmd->add_option("FILE", *path, "mesh file (.obj .ply .off .stl)")->required();
  cmd->add_flag("--json", *json, "print one JSON object");
  cmd->callback([path, json, &exit_code] {
    auto mesh = read_mesh(*path);
    if (!mesh) {
      exit_code = fail("", mesh.error().message);
      return;
    }
    auto report = analyze_topology(*mesh);
    if (!report) {
      exit_code = fail(*path, report.error());
      return;
    }
    if (*json) print_json(*report);
    else print_human(*path, *report);
    exit_code = 0;
  });
}

}  // namespace tessera::cli
