// `tessera decode IN.tess -o OUT.{obj,ply,off,stl} [--json] [--repeat N]`: decompress a .tess file.
// With --repeat N the file is decoded N times in memory and the best time is reported (no file I/O in it).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>

#include <fmt/format.h>

#include "common.h"
#include "tessera/codec/codec.h"
#include "tessera/io/mesh_io.h"

namespace tessera::cli {

void add_decode_command(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand("decode", "Decompress a .tess file into a mesh file");
  struct Args {
    std::string in, out;
    bool json = false;
    int repeat = 1;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("IN", a->in, "input .tess file")->required();
  cmd->add_option("-o,--output", a->out, "output mesh (.obj .ply .off .stl)")->required();
  cmd->add_flag("--json", a->json, "print one JSON object");
  cmd->add_option("--repeat", a->repeat, "decode N times in memory, report the best time")->check(CLI::Range(1, 100000));
  cmd->callback([a, &exit_code] {
    auto bytes = read_file(a->in);
    if (!bytes) {
      exit_code = fail(a->in, bytes.error().message);
      return;
    }
    const std::span<const std::uint8_t> span(reinterpret_cast<const std::uint8_t*>(bytes->data()), bytes->size());
    double best = 1e300;
    Result<Mesh> mesh = Mesh{};
    for (int i = 0; i < a->repeat; ++i) {
      const auto t0 = std::chrono::steady_clock::now();
      mesh = decode_mesh(span);
      best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      if (!mesh) {
        exit_code = fail(a->in, mesh.error().message);
        return;
      }
    }
    if (auto s = write_mesh(a->out, *mesh); !s) {
      exit_code = fail(a->out, s.error().message);
      return;
    }
    if (a->json) {
      Json j;
      j.begin_object();
      j.value("vertices", static_cast<unsigned long long>(mesh->num_vertices()));
      j.value("faces", static_cast<unsigned long long>(mesh->num_faces()));
      j.value("seconds", best);
      j.end_object();
      std::fputs(j.str().c_str(), stdout);
    } else {
      std::fputs(fmt::format("{}: {} vertices, {} faces decoded in {:.4f} s ({:.1f} M triangles/s)\n", a->out,
                             mesh->num_vertices(), mesh->num_faces(), best,
                             best > 0 ? static_cast<double>(mesh->num_faces()) / best * 1e-6 : 0.0)
                     .c_str(),
                 stdout);
    }
  });
}

}  // namespace tessera::cli
