// `tessera convert IN OUT`: reads a mesh in one format and writes it in another (format from each extension,
// or --from / --to; "-" for stdin / stdout). Output is atomic: on any failure no output file is left.
#include <memory>
#include <optional>
#include <string>

#include "common.h"
#include "tessera/io/mesh_io.h"

namespace tessera::cli {
namespace {

std::optional<MeshFormat> parse_format(const std::string& s) {
  if (s == "obj") return MeshFormat::kObj;
  if (s == "ply") return MeshFormat::kPly;
  if (s == "off") return MeshFormat::kOff;
  if (s == "stl") return MeshFormat::kStl;
  return std::nullopt;
}

}  // namespace

void add_convert_command(CLI::App& app, int& exit_code) {
  struct Opts {
    std::string in, out, from, to;
    bool ascii = false;
    bool json = false;
  };
  auto opts = std::make_shared<Opts>();
  CLI::App* cmd = app.add_subcommand("convert", "Convert a mesh between OBJ, PLY, OFF and STL");
  cmd->add_option("IN", opts->in, "input mesh (.obj .ply .off .stl, or - for stdin with --from)")->required();
  cmd->add_option("OUT", opts->out, "output mesh (.obj .ply .off .stl, or - for stdout with --to)")->required();
  cmd->add_option("--from", opts->from, "input format when it cannot come from the extension")
      ->check(CLI::IsMember({"obj", "ply", "off", "stl"}));
  cmd->add_option("--to", opts->to, "output format when it cannot come from the extension")
      ->check(CLI::IsMember({"obj", "ply", "off", "stl"}));
  cmd->add_flag("--ascii", opts->ascii, "write PLY / STL as ascii instead of binary");
  cmd->add_flag("--json", opts->json, "print vertex / face counts and output size as JSON on stdout");
  cmd->callback([opts, &exit_code] {
    ReadOptions ro;
    if (!opts->from.empty()) ro.format = parse_format(opts->from);
    if (opts->in == "-" && !ro.format) {
      exit_code = fail("<stdin>", "reading stdin needs --from FORMAT");
      return;
    }
    if (opts->out == "-" && opts->to.empty()) {
      exit_code = fail("<stdout>", "writing stdout needs --to FORMAT");
      return;
    }
    auto mesh = read_mesh(opts->in, ro);
    if (!mesh.ok()) {
      exit_code = fail("", mesh.error());
      return;
    }
    WriteOptions wo;
    if (!opts->to.empty()) wo.format = parse_format(opts->to);
    wo.ply_ascii = wo.stl_ascii = opts->ascii;
    MeshFormat out_format;
    if (wo.format) {
      out_format = *wo.format;
    } else {
      auto f = format_from_path(opts->out);
      if (!f.ok()) {
        exit_code = fail("", f.error());
        return;
      }
      out_format = *f;
    }
    wo.format = out_format;
    auto bytes = write_mesh_to_memory(*mesh, out_format, wo);
    if (!bytes.ok()) {
      exit_code = fail(opts->out == "-" ? "<stdout>" : opts->out, bytes.error());
      return;
    }
    if (Status s = write_file_atomic(opts->out, *bytes); !s.ok()) {
      exit_code = fail("", s.error());
      return;
    }
    if (opts->json && opts->out != "-") {
      Json j;
      j.begin_object()
          .value("input", opts->in)
          .value("output", opts->out)
          .value("format", to_string(out_format))
          .value("vertices", static_cast<unsigned long long>(mesh->num_vertices()))
          .value("faces", static_cast<unsigned long long>(mesh->num_faces()))
          .value("bytes", static_cast<unsigned long long>(bytes->size()))
          .end_object();
      std::fputs(j.str().c_str(), stdout);
    }
    exit_code = 0;
  });
}

}  // namespace tessera::cli
