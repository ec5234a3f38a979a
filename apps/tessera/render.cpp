// tessera render IN -o OUT.png: software-rendered picture of a mesh (vertex colours, e.g. from measure --color).
#include <memory>
#include <string>

#include "common.h"
#include "tessera/io/mesh_io.h"
#include "tessera/metric/render.h"

namespace tessera::cli {

namespace {

struct RenderArgs {
  std::string in, out;
  int width = 800, height = 800;
  std::string view = "z";
  bool flat = false;
};

int run_render(const RenderArgs& args) {
  metric::RenderOptions opt;
  opt.width = args.width;
  opt.height = args.height;
  opt.smooth = !args.flat;
  if (args.view == "x") opt.view = metric::View::kX;
  else if (args.view == "y") opt.view = metric::View::kY;
  else if (args.view == "z") opt.view = metric::View::kZ;
  else if (args.view == "iso") opt.view = metric::View::kIso;
  else return fail("--view", "expected x, y, z or iso");
  Result<Mesh> mesh = read_mesh(args.in);
  if (!mesh.ok()) return fail("", mesh.error());  // io messages name the file
  Result<metric::Image> img = metric::render_mesh(*mesh, opt);
  if (!img.ok()) return fail(args.in, img.error());
  Result<std::string> png = metric::encode_png(*img);
  if (!png.ok()) return fail(args.out, png.error());
  if (Status s = write_file_atomic(args.out, *png); !s.ok()) return fail("", s.error());
  return 0;
}

}  // namespace

void add_render_command(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<RenderArgs>();
  CLI::App* cmd = app.add_subcommand(
      "render", "Render a mesh to PNG (orthographic, z-buffer, vertex colours with Lambert shading)");
  cmd->add_option("IN", args->in, "Input mesh (vertex colours are used when present)")->required();
  cmd->add_option("-o,--output", args->out, "Output PNG file")->required();
  cmd->add_option("--width", args->width, "Image width in pixels")->capture_default_str();
  cmd->add_option("--height", args->height, "Image height in pixels")->capture_default_str();
  cmd->add_option("--view", args->view, "View along -x, -y, -z or the (1,1,1) diagonal: x|y|z|iso")
      ->capture_default_str();
  cmd->add_flag("--flat", args->flat, "Flat shading (face normals) instead of smooth");
  cmd->callback([args, &exit_code] { exit_code = run_render(*args); });
}

}  // namespace tessera::cli
