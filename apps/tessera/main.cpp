// tessera: command-line entry point. Each subcommand lives in its own file and registers itself here.
#include <CLI/CLI.hpp>

#include "common.h"

int main(int argc, char** argv) {
  CLI::App app{"tessera: represent, measure, approximate and compress 3D surface meshes"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "tessera 0.1.0");
  int exit_code = 0;
  tessera::cli::add_info_command(app, exit_code);
  tessera::cli::add_convert_command(app, exit_code);
  tessera::cli::add_encode_command(app, exit_code);
  tessera::cli::add_decode_command(app, exit_code);
  tessera::cli::add_strip_command(app, exit_code);
  tessera::cli::add_measure_command(app, exit_code);
  tessera::cli::add_render_command(app, exit_code);
  tessera::cli::add_simplify_command(app, exit_code);
  tessera::cli::add_lods_command(app, exit_code);
  tessera::cli::add_compare_command(app, exit_code);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  return exit_code;
}
