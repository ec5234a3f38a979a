// Trainer and meter of the Edgebreaker connectivity priors (conn_priors.h, conn_priors.cpp).
//
//   bench_conn_priors train OUT.h MESH...            codes each mesh's connectivity from the 1/2 start and writes
//                                                    the prior tables fitted to the models' final states
//   bench_conn_priors tune @TRAINLIST MESH...        the same trained in memory, then eval of MESH... with it
//   bench_conn_priors eval MESH...                   per mesh: connectivity bits from the 1/2 start and from the
//                                                    priors (the codec's default), bits per vertex, totals
//
// "@FILE" stands for the paths listed in FILE, one a line (bench/make_conn_priors.sh runs the training). The
// measurement-only knob TP_PARTS (any of b, w) keeps only the bit or the weight table. Meshes that are not all
// triangles or fail to encode are skipped (reported on stderr). The training set must not hold the dev corpus.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include "tessera/codec/edgebreaker/edgebreaker.h"
#include "tessera/codec/quantization.h"
#include "tessera/io/mesh_io.h"

using namespace tessera;

namespace {

bool load(const std::string& path, Mesh& out) {
  auto m = read_mesh(path);
  if (!m.ok() || !m->validate().ok() || !m->all_triangles() || m->num_faces() == 0) {
    std::fprintf(stderr, "skip %s\n", path.c_str());
    return false;
  }
  out = std::move(*m);
  return true;
}

std::string base(const std::string& p) {
  const auto s = p.rfind('/');
  return s == std::string::npos ? p : p.substr(s + 1);
}

struct Tables {
  std::vector<std::int8_t> bits;
  std::vector<std::int32_t> weights;
  std::vector<std::string> used;
};

// Per mesh, from the 1/2 start: each binary model's final probability p_i and update count n_i (saturating at
// 127), and the mixer weights. A model's prior is the mean of its p_i weighted by n_i (0 if no mesh used it), in
// the stretch domain / 16; a weight's the plain mean.
Tables train_tables(const std::vector<std::string>& paths) {
  Tables t;
  std::vector<double> psum, nsum, wsum;
  for (const auto& path : paths) {
    Mesh mesh;
    if (!load(path, mesh)) continue;
    const auto quant = codec::Quantizer::fit(mesh.positions(), 12);
    codec::eb::ConnModels models;  // the 1/2 start, not the current priors
    auto r = codec::eb::encode(mesh, quant, 1, models);
    if (!r.ok()) {
      std::fprintf(stderr, "skip %s: %s\n", path.c_str(), r.error().message.c_str());
      continue;
    }
    std::size_t ib = 0, iw = 0;
    models.visit(
        [&](entropy::WarmBitModel& b) {
          if (ib >= psum.size()) psum.push_back(0), nsum.push_back(0);
          psum[ib] += b.n * ((static_cast<double>(b.fast) + b.slow) / 2);
          nsum[ib++] += b.n;
        },
        [&](std::int32_t& w) {
          if (iw >= wsum.size()) wsum.push_back(0);
          wsum[iw++] += w;
        });
    t.used.push_back(base(path));
  }
  for (std::size_t j = 0; j < psum.size(); ++j) {
    std::int8_t x = 0;
    if (nsum[j] > 0) {
      const auto p12 = static_cast<std::int32_t>(std::lround(psum[j] / nsum[j] / 16));
      const std::int32_t st = codec::eb::kStretch[static_cast<std::size_t>(std::clamp(p12, 1, 4094))];
      x = static_cast<std::int8_t>(std::clamp(static_cast<std::int32_t>(std::lround(st / 16.0)), -127, 127));
      if (x == 0) x = st >= 0 ? 1 : -1;  // 0 marks an unseen context (exactly 1/2)
    }
    t.bits.push_back(x);
  }
  const double nm = t.used.empty() ? 1.0 : static_cast<double>(t.used.size());
  for (const double w : wsum) t.weights.push_back(static_cast<std::int32_t>(std::lround(w / nm)));
  if (const char* parts = std::getenv("TP_PARTS")) {
    if (!std::strchr(parts, 'b')) t.bits.clear();
    if (!std::strchr(parts, 'w')) t.weights.clear();
  }
  return t;
}

int write_header(const char* out_path, const Tables& t) {
  std::FILE* f = std::fopen(out_path, "w");
  if (!f) return 1;
  std::fprintf(f,
               "// Trained priors of the Edgebreaker connectivity models (ConnModels, edgebreaker.h; the entries are\n"
               "// described in conn_priors.cpp). Generated, do not edit: bash bench/make_conn_priors.sh (bench_conn_priors\n"
               "// train) from these %zu meshes of CGAL's data/meshes (/usr/share/doc/libcgal-dev/data.tar.gz: of its\n"
               "// triangle meshes with 100 vertices or more, none of the dev corpus nor a variant of one, two thirds; the\n"
               "// rest, bench/conn_priors_heldout.txt, held out), each coded from the 1/2 start:\n//",
               t.used.size());
  std::size_t col = 2;
  for (const auto& u : t.used) {
    if (col + u.size() + 1 > 114) std::fprintf(f, "\n//"), col = 2;
    std::fprintf(f, " %s", u.c_str());
    col += u.size() + 1;
  }
  std::fprintf(f, "\n#pragma once\n\n#include <array>\n#include <cstdint>\n\nnamespace tessera::codec::eb::priors {\n");
  auto table = [&](const char* type, const char* name, const auto& v, std::size_t per_line) {
    std::fprintf(f, "inline constexpr std::array<%s, %zu> %s{\n", type, v.size(), name);
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (i % per_line == 0) std::fprintf(f, "   ");
      std::fprintf(f, " %d,", static_cast<int>(v[i]));
      if (i % per_line == per_line - 1 || i + 1 == v.size()) std::fprintf(f, "\n");
    }
    std::fprintf(f, "};\n");
  };
  table("std::int8_t", "kBits", t.bits, 24);
  table("std::int32_t", "kWeights", t.weights, 10);
  std::fprintf(f, "}  // namespace tessera::codec::eb::priors\n");
  std::fclose(f);
  std::printf("trained on %zu meshes: %zu models, %zu weights -> %s\n", t.used.size(), t.bits.size(),
              t.weights.size(), out_path);
  return 0;
}

// Connectivity bits per mesh from the 1/2 start and from the priors: the compiled ones (t == nullptr) or `t`.
int eval(const std::vector<std::string>& paths, const Tables* t) {
  std::uint64_t t0 = 0, t1 = 0, tv = 0;
  std::printf("%-28s %9s %10s %10s %8s %8s %7s\n", "mesh", "vertices", "bits_1/2", "bits_prior", "bpv_1/2", "bpv_pr",
              "gain%");
  auto row = [](const std::string& name, std::uint64_t nv, std::uint64_t x, std::uint64_t y) {
    std::printf("%-28s %9llu %10llu %10llu %8.3f %8.3f %7.2f\n", name.c_str(), static_cast<unsigned long long>(nv),
                static_cast<unsigned long long>(x), static_cast<unsigned long long>(y),
                static_cast<double>(x) / static_cast<double>(nv), static_cast<double>(y) / static_cast<double>(nv),
                100.0 * (static_cast<double>(x) - static_cast<double>(y)) / static_cast<double>(x));
  };
  for (const auto& path : paths) {
    Mesh mesh;
    if (!load(path, mesh)) continue;
    const auto quant = codec::Quantizer::fit(mesh.positions(), 12);
    codec::eb::ConnModels flat, primed;
    auto a = codec::eb::encode(mesh, quant, 1, flat);
    if (t) codec::eb::apply_priors(primed, t->bits, t->weights);
    auto b = t ? codec::eb::encode(mesh, quant, 1, primed) : codec::eb::encode(mesh, quant, 1);
    if (!a.ok() || !b.ok()) {
      std::fprintf(stderr, "skip %s: encode failed\n", path.c_str());
      continue;
    }
    const std::uint64_t x = 8 * a->connectivity.size(), y = 8 * b->connectivity.size(), nv = mesh.num_vertices();
    t0 += x, t1 += y, tv += nv;
    row(base(path), nv, x, y);
  }
  if (tv == 0) return 1;
  row("total", tv, t0, t1);
  return 0;
}

std::vector<std::string> paths_of(int argc, char** argv) {
  std::vector<std::string> out;
  for (int i = 0; i < argc; ++i) {
    if (argv[i][0] != '@') {
      out.emplace_back(argv[i]);
      continue;
    }
    std::FILE* f = std::fopen(argv[i] + 1, "r");
    if (!f) continue;
    char line[4096];
    while (std::fgets(line, sizeof line, f)) {
      std::string s(line);
      while (!s.empty() && (s.back() == '\n' || s.back() == '\r')) s.pop_back();
      if (!s.empty()) out.push_back(s);
    }
    std::fclose(f);
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc >= 3 && std::strcmp(argv[1], "train") == 0) return write_header(argv[2], train_tables(paths_of(argc - 3, argv + 3)));
  if (argc >= 3 && std::strcmp(argv[1], "tune") == 0) {
    const Tables t = train_tables(paths_of(1, argv + 2));
    return eval(paths_of(argc - 3, argv + 3), &t);
  }
  if (argc >= 3 && std::strcmp(argv[1], "eval") == 0) return eval(paths_of(argc - 2, argv + 2), nullptr);
  std::fprintf(stderr, "usage: bench_conn_priors train OUT.h MESH... | tune @TRAINLIST MESH... | eval MESH...\n");
  return 2;
}
