// `tessera decode IN.tess -o OUT.{obj,ply,off,stl} [--lod K | --bytes B | --max-error E] [--json] [--repeat N]`:
// decompress a .tess file. A progressive stream (docs/progressive.md) decodes to LOD K, to the finest LOD held by
// its first B bytes, or to the coarsest LOD whose stored Hausdorff distance is <= E x the bounding-box diagonal;
// a truncated progressive file decodes to its last complete LOD with a warning.
// With --repeat N the file is decoded N times in memory and the best time is reported (no file I/O in it); the
// decodes share one MeshDecoder (codec.h: the fast codec's geometry thread is created once and parked between
// them) unless --fresh makes each one a fresh decode_mesh call.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <string_view>

#include <fmt/format.h>

#include "common.h"
#include "tessera/codec/codec.h"
#include "tessera/codec/progressive/progressive.h"
#include "tessera/io/mesh_io.h"

namespace tessera::cli {

void add_decode_command(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand("decode", "Decompress a .tess file into a mesh file");
  struct Args {
    std::string in, out;
    bool json = false;
    int repeat = 1;
    int lod = -1;
    long long max_bytes = -1;
    double max_error = -1;
    unsigned threads = 0;
    bool fresh = false;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("IN", a->in, "input .tess file")->required();
  cmd->add_option("-o,--output", a->out, "output mesh (.obj .ply .off .stl)")->required();
  cmd->add_flag("--json", a->json, "print one JSON object");
  auto* lod = cmd->add_option("--lod", a->lod, "progressive stream: decode LOD K (0 = base mesh)")->check(CLI::NonNegativeNumber);
  auto* by = cmd->add_option("--bytes", a->max_bytes, "progressive stream: decode the finest LOD within the first B bytes")
                 ->check(CLI::PositiveNumber);
  auto* me = cmd->add_option("--max-error", a->max_error,
                             "progressive stream: the coarsest LOD whose Hausdorff distance is <= E x bbox diagonal")
                 ->check(CLI::NonNegativeNumber);
  lod->excludes(by)->excludes(me);
  by->excludes(me);
  cmd->add_option("--repeat", a->repeat, "decode N times in memory, report the best time")->check(CLI::Range(1, 100000));
  cmd->add_option("--threads", a->threads,
                  "threads the decoder may use (0 = all cores, the default; 1 = one; today only --codec fast streams use a second)")
      ->check(CLI::Range(0u, 256u));
  cmd->add_flag("--fresh", a->fresh,
                "with --repeat: every decode a fresh call (default: one reused decoder, whose second thread is kept "
                "between the decodes)");
  cmd->callback([a, &exit_code] {
    auto bytes = read_file(a->in);
    if (!bytes) {
      exit_code = fail(a->in, bytes.error().message);
      return;
    }
    std::span<const std::uint8_t> span(reinterpret_cast<const std::uint8_t*>(bytes->data()), bytes->size());
    const bool progressive = span.size() > 5 && std::string_view(bytes->data(), 4) == "TESS" && span[5] == 7;
    const bool lod_option = a->lod >= 0 || a->max_bytes >= 0 || a->max_error >= 0;
    if (lod_option && !progressive) {
      exit_code = fail(a->in, "--lod/--bytes/--max-error need a progressive stream (tessera encode --progressive)");
      return;
    }
    int want = -1;
    ProgressiveDecodeInfo info;
    if (progressive) {
      auto h = progressive_lods(span);
      if (!h) {
        exit_code = fail(a->in, h.error().message);
        return;
      }
      const int nl = static_cast<int>(h->lods.size());
      if (a->lod >= nl) {
        exit_code = fail(a->in, fmt::format("--lod {}: the stream has LODs 0..{}", a->lod, nl - 1));
        return;
      }
      want = a->lod;
      if (a->max_bytes >= 0) {
        want = -1;
        for (int k = 0; k < nl; ++k)
          if (h->lods[static_cast<std::size_t>(k)].end_offset <= static_cast<unsigned long long>(a->max_bytes)) want = k;
        if (want < 0) {
          exit_code = fail(a->in, fmt::format("--bytes {}: the base mesh needs {} bytes", a->max_bytes,
                                              h->lods[0].end_offset));
          return;
        }
      }
      if (a->max_error >= 0) {
        want = nl - 1;
        for (int k = nl - 1; k >= 0; --k)
          if (h->lods[static_cast<std::size_t>(k)].hausdorff <= a->max_error * h->diagonal) want = k;
          else break;
      }
    }
    double best = 1e300;
    Result<Mesh> mesh = Mesh{};
    MeshDecoder decoder;
    for (int i = 0; i < a->repeat; ++i) {
      const auto t0 = std::chrono::steady_clock::now();
      DecodeOptions dopt;
      dopt.threads = a->threads;
      mesh = progressive ? progressive_decode(span, want, &info)
             : a->fresh  ? decode_mesh(span, dopt)
                         : decoder.decode(span, dopt);
      best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      if (!mesh) {
        exit_code = fail(a->in, mesh.error().message);
        return;
      }
    }
    if (progressive && info.truncated)
      std::fputs(fmt::format("tessera: warning: {}: the stream is truncated ({} bytes); decoded LOD {} of {} "
                             "({} vertices)\n", a->in, span.size(), info.lod, info.lods - 1, mesh->num_vertices())
                     .c_str(),
                 stderr);
    if (auto s = write_mesh(a->out, *mesh); !s) {
      exit_code = fail(a->out, s.error().message);
      return;
    }
    if (a->json) {
      Json j;
      j.begin_object();
      j.value("vertices", static_cast<unsigned long long>(mesh->num_vertices()));
      j.value("faces", static_cast<unsigned long long>(mesh->num_faces()));
      if (progressive) {
        j.value("lod", info.lod);
        j.value("lods", info.lods);
        j.value("truncated", info.truncated);
      }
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
