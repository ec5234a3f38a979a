// `tessera encode IN -o OUT.tess [--bits Q | --max-error E] [--json]`: compress a triangle mesh to .tess.
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "common.h"
#include "tessera/codec/codec.h"
#include "tessera/codec/progressive/progressive.h"
#include "tessera/io/mesh_io.h"

namespace tessera::cli {

void add_encode_command(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand("encode", "Compress a triangle mesh into a .tess file");
  struct Args {
    std::string in, out;
    int bits = 12;
    double max_error = -1;
    bool json = false;
    std::string codec = "edgebreaker";
    bool progressive = false;
    std::string method = "collapse";
    std::string guided_mode = "interleaved";
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("IN", a->in, "input mesh (.obj .ply .off .stl)")->required();
  cmd->add_option("-o,--output", a->out, "output .tess file")->required();
  auto* bits = cmd->add_option("--bits", a->bits, "quantization bits per coordinate (1..24, default 12)")
                   ->check(CLI::Range(1, 24));
  auto* err = cmd->add_option("--max-error", a->max_error,
                              "choose the smallest bits whose per-coordinate error is <= E (absolute units)")
                  ->check(CLI::PositiveNumber);
  bits->excludes(err);
  std::string codec_help = "connectivity coder (all accept any triangle mesh):";
  std::vector<std::string> codec_names;
  for (const auto& c : available_codecs()) {
    codec_help += fmt::format(" {} = {};", c.name, c.summary);
    codec_names.emplace_back(c.name);
  }
  codec_help.back() = '.';
  cmd->add_option("--codec", a->codec, codec_help)->check(CLI::IsMember(codec_names));
  auto* prog = cmd->add_flag("--progressive", a->progressive,
                             "progressive stream (same as --codec progressive): base mesh + batches of vertex splits; "
                             "every batch prefix decodes (see `tessera lods`, `tessera decode --lod`)");
  cmd->add_option("--method", a->method,
                  "progressive simplification: collapse (half-edge collapses, default) or removal (vertex removal "
                  "of degree <= 8, coded as triangle + edge swaps)")
      ->check(CLI::IsMember({"collapse", "removal"}))
      ->needs(prog);
  auto* gmode = cmd->add_option("--guided-mode", a->guided_mode,
                                "with --codec guided: interleaved (each new vertex's position at its code, default) "
                                "or positions-first (all positions first, then connectivity ranked over them)")
                   ->check(CLI::IsMember({"interleaved", "positions-first"}));
  cmd->add_flag("--json", a->json, "print one JSON object with the sizes (--codec guided adds codes, "
                                   "share_of_code_0, E_G, E_V, connectivity_bits_per_vertex)");
  cmd->callback([a, gmode, &exit_code] {
    if (gmode->count() > 0 && a->codec != "guided") {
      exit_code = fail(a->in, "--guided-mode needs --codec guided");
      return;
    }
    auto mesh = read_mesh(a->in);
    if (!mesh) {
      exit_code = fail(a->in, mesh.error().message);
      return;
    }
    EncodeOptions opt;
    opt.bits = a->bits;
    opt.max_error = a->max_error;
    opt.codec = find_codec(a->codec)->id;  // CLI::IsMember guarantees a known name
    if (a->progressive) {
      if (opt.codec != CodecId::kEdgebreaker && opt.codec != CodecId::kProgressive) {
        exit_code = fail(a->in, "--progressive cannot be combined with --codec " + a->codec);
        return;
      }
      opt.codec = CodecId::kProgressive;
      a->codec = "progressive";
    }
    opt.guided_positions_first = a->guided_mode == "positions-first";
    EncodeStats st;
    const auto t0 = std::chrono::steady_clock::now();
    auto enc = [&]() -> Result<std::string> {
      if (!a->progressive || a->method != "removal") return encode_mesh(*mesh, opt, &st);
      ProgressiveOptions po;  // the vertex-removal method (docs/progressive.md)
      po.bits = a->bits;
      po.max_error = a->max_error;
      po.method = ProgressiveMethod::kRemoval;
      return progressive_encode(*mesh, po, &st);
    }();
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!enc) {
      exit_code = fail(a->in, enc.error().message);
      return;
    }
    if (auto s = write_file_atomic(a->out, *enc); !s) {
      exit_code = fail(a->out, s.error().message);
      return;
    }
    const double nv = st.vertices ? static_cast<double>(st.vertices) : 1.0;
    const double bpv = 8.0 * static_cast<double>(st.bytes) / nv;
    if (a->json) {
      Json j;
      j.begin_object();
      j.value("vertices", static_cast<unsigned long long>(st.vertices));
      j.value("faces", static_cast<unsigned long long>(st.faces));
      j.value("codec", a->codec);
      j.value("bits", st.bits);
      j.value("bytes", static_cast<unsigned long long>(st.bytes));
      j.value("bits_per_vertex", bpv);
      j.value("connectivity_bits", static_cast<unsigned long long>(st.connectivity_bits));
      j.value("geometry_bits", static_cast<unsigned long long>(st.geometry_bits));
      j.value("header_bytes", static_cast<unsigned long long>(st.header_bytes));
      j.value("max_error", st.max_error);
      j.value("seconds", seconds);
      for (const auto& [key, value] : st.extra) j.value(key.c_str(), value);
      j.end_object();
      std::fputs(j.str().c_str(), stdout);
    } else {
      std::fputs(fmt::format("{}: {} vertices, {} faces -> {} bytes at {} bits ({:.2f} bits/vertex: connectivity "
                             "{:.2f}, geometry {:.2f}), max error {:.3g}, {:.3f} s\n",
                             a->out, st.vertices, st.faces, st.bytes, st.bits, bpv,
                             static_cast<double>(st.connectivity_bits) / nv,
                             static_cast<double>(st.geometry_bits) / nv, st.max_error, seconds)
                     .c_str(),
                 stdout);
    }
  });
}

}  // namespace tessera::cli
