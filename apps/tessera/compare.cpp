// `tessera compare IN [--bits Q] [--codecs a,b] [--repeat N] [--json]`: runs every connectivity coder of the
// .tess format on one mesh and prints, per codec, the connectivity and geometry bits per vertex, the file size,
// encode and decode time (best of N in memory) and whether the decoded mesh is the input up to renumbering
// (codec::verify_round_trip). Exits non-zero if any codec fails or is not lossless.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "common.h"
#include "tessera/codec/codec.h"
#include "tessera/codec/verify.h"
#include "tessera/io/mesh_io.h"

namespace tessera::cli {
namespace {

struct Row {
  std::string codec;
  double conn_bpv = 0, geom_bpv = 0;
  unsigned long long bytes = 0;
  double encode_s = 0, decode_s = 0;
  bool lossless = false;
  std::string error;  // empty when the codec ran; otherwise why it failed
};

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

Row run_codec(const Mesh& mesh, const CodecInfo& codec, int bits, int repeat) {
  Row r;
  r.codec = codec.name;
  EncodeOptions opt;
  opt.codec = codec.id;
  opt.bits = bits;
  EncodeStats st;
  Result<std::string> enc = std::string{};
  r.encode_s = 1e300;
  for (int i = 0; i < repeat; ++i) {
    st = EncodeStats{};
    const auto t0 = std::chrono::steady_clock::now();
    enc = encode_mesh(mesh, opt, &st);
    r.encode_s = std::min(r.encode_s, seconds_since(t0));
    if (!enc) {
      r.error = "encode: " + enc.error().message;
      return r;
    }
  }
  const double nv = std::max<double>(1.0, static_cast<double>(st.vertices));
  r.bytes = enc->size();
  r.conn_bpv = static_cast<double>(st.connectivity_bits) / nv;
  r.geom_bpv = static_cast<double>(st.geometry_bits) / nv;
  const std::span<const std::uint8_t> bytes(reinterpret_cast<const std::uint8_t*>(enc->data()), enc->size());
  Result<Mesh> dec = Mesh{};
  r.decode_s = 1e300;
  for (int i = 0; i < repeat; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    dec = decode_mesh(bytes);
    r.decode_s = std::min(r.decode_s, seconds_since(t0));
    if (!dec) {
      r.error = "decode: " + dec.error().message;
      return r;
    }
  }
  auto check = codec::verify_round_trip(mesh, *dec, st.decoded_to_input, st.bits);
  r.lossless = check.ok();
  if (!check) r.error = "not lossless: " + check.error().message;
  return r;
}

}  // namespace

void add_compare_command(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand("compare", "Run every .tess connectivity coder on one mesh and compare them");
  struct Args {
    std::string in;
    int bits = 12;
    int repeat = 3;
    std::string codecs;
    bool json = false;
  };
  auto a = std::make_shared<Args>();
  std::string names;
  for (const auto& c : available_codecs()) names += (names.empty() ? "" : ",") + std::string(c.name);
  cmd->add_option("IN", a->in, "input triangle mesh (.obj .ply .off .stl)")->required();
  cmd->add_option("--bits", a->bits, "quantization bits per coordinate (1..24, default 12)")->check(CLI::Range(1, 24));
  cmd->add_option("--codecs", a->codecs, "comma-separated subset to run (default: all of " + names + ")");
  cmd->add_option("--repeat", a->repeat, "encode and decode N times in memory, report the best times (default 3)")
      ->check(CLI::Range(1, 1000));
  cmd->add_flag("--json", a->json,
                "print a JSON array of {codec, connectivity_bits_per_vertex, geometry_bits_per_vertex, bytes, "
                "encode_seconds, decode_seconds, lossless}");
  cmd->callback([a, &exit_code] {
    std::vector<const CodecInfo*> chosen;
    if (a->codecs.empty()) {
      for (const auto& c : available_codecs()) chosen.push_back(&c);
    } else {
      std::stringstream ss(a->codecs);
      std::string name;
      while (std::getline(ss, name, ',')) {
        const CodecInfo* c = find_codec(name);
        if (!c) {
          exit_code = fail(a->in, fmt::format("unknown codec '{}' (known: {})", name,
                                              [&] {
                                                std::string s;
                                                for (const auto& k : available_codecs())
                                                  s += (s.empty() ? "" : ", ") + std::string(k.name);
                                                return s;
                                              }()));
          return;
        }
        chosen.push_back(c);
      }
    }
    auto mesh = read_mesh(a->in);
    if (!mesh) {
      exit_code = fail(a->in, mesh.error().message);
      return;
    }
    if (!mesh->all_triangles()) {
      exit_code = fail(a->in, "the .tess codecs take triangle meshes (triangulate first: tessera convert --help)");
      return;
    }
    std::vector<Row> rows;
    for (const CodecInfo* c : chosen) {
      if (stderr_is_tty()) std::fprintf(stderr, "\rcompare: %-12s", c->name);
      rows.push_back(run_codec(*mesh, *c, a->bits, a->repeat));
    }
    if (stderr_is_tty()) std::fprintf(stderr, "\r%30s\r", "");
    bool all_ok = true;
    for (const Row& r : rows) all_ok = all_ok && r.error.empty() && r.lossless;
    if (a->json) {
      Json j;
      j.begin_array();
      for (const Row& r : rows) {
        j.begin_object();
        j.value("codec", r.codec);
        j.value("connectivity_bits_per_vertex", r.conn_bpv);
        j.value("geometry_bits_per_vertex", r.geom_bpv);
        j.value("bytes", r.bytes);
        j.value("encode_seconds", r.error.empty() || r.encode_s < 1e300 ? r.encode_s : 0.0);
        j.value("decode_seconds", r.decode_s < 1e300 ? r.decode_s : 0.0);
        j.value("lossless", r.lossless);
        if (!r.error.empty()) j.value("error", r.error);
        j.end_object();
      }
      j.end_array();
      std::fputs(j.str().c_str(), stdout);
    } else {
      std::string out = fmt::format("{}: {} vertices, {} faces, {} bits\n", a->in, mesh->num_vertices(),
                                    mesh->num_faces(), a->bits);
      out += fmt::format("{:<12} {:>10} {:>10} {:>10} {:>10} {:>10} {:>9}\n", "codec", "conn b/v", "geom b/v",
                         "bytes", "encode s", "decode s", "lossless");
      for (const Row& r : rows) {
        if (!r.error.empty() && r.bytes == 0) {
          out += fmt::format("{:<12} failed: {}\n", r.codec, r.error);
          continue;
        }
        out += fmt::format("{:<12} {:>10.3f} {:>10.3f} {:>10} {:>10.4f} {:>10.4f} {:>9}\n", r.codec, r.conn_bpv,
                           r.geom_bpv, r.bytes, r.encode_s, r.decode_s < 1e300 ? r.decode_s : 0.0,
                           r.lossless ? "yes" : "NO");
        if (!r.error.empty()) out += fmt::format("{:<12} {}\n", "", r.error);
      }
      std::fputs(out.c_str(), stdout);
    }
    if (!all_ok) {
      for (const Row& r : rows)
        if (!r.error.empty()) {
          exit_code = fail(a->in, r.codec + ": " + r.error);
          return;
        }
    }
  });
}

}  // namespace tessera::cli
