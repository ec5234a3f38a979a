// Trainer of the geometry models' priors (src/tessera/codec/geometry_priors.h, docs/format.md §7).
//
// Like the context initialisation tables of H.264's CABAC (Marpe, Schwarz & Wiegand 2003), which were fitted
// offline on training sequences, the geometry coder's binary models start from probabilities measured on a training
// set of meshes that are not in the dev corpus. Each training mesh is encoded at 12 bits with the Edgebreaker codec
// (default options); its geometry stream is re-encoded with every model at p = 1/2, n = 0 (no prior), and the final
// state of each model of the pass the encoder kept (world or rotated frame) is recorded. A slot's prior p is the
// update-count weighted mean of those final probabilities over the training meshes, per frame; its initial count
// n0 (the warm-up stage the model starts from: how much the prior is trusted) is one value per frame and model
// family, each either a count or derived per slot from the spread of the meshes' probabilities (a Beta prior's
// pseudo-count p (1 - p) / var - 1, the method of moments). The counts are chosen by two-fold cross-validation on
// the training set (train on one half, measure the other; coordinate descent from the best single count), never
// on the dev corpus. The program prints the candidates' geometry bytes on the training folds and on the --eval
// sets, then writes the chosen table.
//
// Usage: train_priors --out HEADER [--n0 N | --n0 var] TRAIN.off... [--eval NAME FILE.off...]...
// Without --n0 (or with --n0 family) the cross-validation picks; the table is fitted on the whole training set.
// The committed table: TRAIN = the 25 meshes listed in docs/format.md §7 (CGAL's data/meshes), 12 bits.
#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "tessera/codec/codec.h"
#include "tessera/codec/container.h"
#include "tessera/codec/edgebreaker/edgebreaker.h"
#include "tessera/codec/prediction.h"
#include "tessera/io/mesh_io.h"

namespace {

using namespace tessera;
using tessera::codec::IVec3;
constexpr std::size_t kSlots = codec::kGeometryPriorSlots;

// One mesh's geometry problem exactly as the Edgebreaker encoder hands it to encode_positions.
struct Problem {
  std::string name;
  Mesh mesh;
  std::uint64_t manifold_faces = 0;
  std::vector<std::uint32_t> opposite;
  std::vector<IVec3> q;
  std::int32_t max_code = 0;
  std::size_t geometry_bytes = 0;  // the geometry section the library wrote
};

bool load(const std::string& path, Problem& pr) {
  pr.name = path.substr(path.find_last_of('/') + 1);
  auto in = read_mesh(path);
  if (!in.ok()) return std::fprintf(stderr, "%s: %s\n", path.c_str(), in.error().message.c_str()), false;
  EncodeOptions opt;
  opt.threads = 1;
  auto bytes = encode_mesh(*in, opt);
  if (!bytes.ok()) return std::fprintf(stderr, "%s: %s\n", path.c_str(), bytes.error().message.c_str()), false;
  const auto* data = reinterpret_cast<const std::uint8_t*>(bytes->data());
  auto pc = codec::parse_container({data, bytes->size()});
  if (!pc.ok()) return false;
  const codec::SectionView* conn = pc->find(codec::kSectionConnectivity);
  const codec::SectionView* geom = pc->find(codec::kSectionGeometry);
  if (!conn || !geom) return false;
  codec::eb::DecodeLimits lim{pc->header.num_vertices, pc->header.num_faces};
  auto c = codec::eb::decode_connectivity(conn->bytes, lim);
  if (!c.ok()) return std::fprintf(stderr, "%s: %s\n", path.c_str(), c.error().message.c_str()), false;
  pr.max_code = static_cast<std::int32_t>((1u << pc->header.bits) - 1u);
  std::vector<Vec3f> codes(c->num_vertices);
  entropy::RangeDecoder dec(geom->bytes.data(), geom->bytes.size(), entropy::RangeDecoder::kTrimmed);
  if (!codec::decode_position_codes(c->corners, c->manifold_faces, c->opposite, pr.max_code, dec, codes).ok())
    return false;
  pr.q.resize(codes.size());
  for (std::size_t v = 0; v < codes.size(); ++v)
    for (int k = 0; k < 3; ++k) pr.q[v][k] = static_cast<std::int32_t>(std::bit_cast<std::uint32_t>(codes[v][k]) & 0xFFFFFFu);
  pr.manifold_faces = c->manifold_faces;
  pr.opposite = std::move(c->opposite);
  for (std::size_t v = 0; v < codes.size(); ++v) pr.mesh.add_vertex({0, 0, 0});
  pr.mesh.assign_triangles(std::move(c->corners));
  pr.geometry_bytes = geom->bytes.size();
  // Sanity: the library's own priors reproduce its geometry section.
  const std::size_t again = codec::encode_positions(pr.mesh, pr.manifold_faces, pr.opposite, pr.q, pr.max_code).size();
  if (again != pr.geometry_bytes)
    return std::fprintf(stderr, "%s: re-encoding gives %zu bytes, not %zu\n", path.c_str(), again, pr.geometry_bytes), false;
  return true;
}

std::size_t geometry_bytes(const Problem& pr, const codec::GeometryPriors* priors, codec::GeometryModelTally* t = nullptr) {
  return codec::encode_positions_with(pr.mesh, pr.manifold_faces, pr.opposite, pr.q, pr.max_code, priors, t).size();
}

// A prior table in the format's layout.
struct Table {
  std::vector<std::uint16_t> p[2];
  std::vector<std::uint8_t> n[2];
  codec::GeometryPriors view() const { return {{p[0].data(), p[1].data()}, {n[0].data(), n[1].data()}}; }
};

// Per-mesh tallies of a set of problems (models start without priors).
std::vector<codec::GeometryModelTally> tallies(const std::vector<Problem>& set) {
  std::vector<codec::GeometryModelTally> out(set.size());
  for (std::size_t i = 0; i < set.size(); ++i) geometry_bytes(set[i], nullptr, &out[i]);
  return out;
}

// Trust rule: n0 >= 0 for every slot, or -1: per slot from the spread across meshes (capped at `cap`).
// pooled: one table for both frames.
constexpr int kFamilies = 9;
using Trust = std::array<int, 2 * kFamilies>;  // per frame and model family: n0, or -1 for the spread rule
Trust uniform(int n0) { Trust t; t.fill(n0); return t; }
std::string trust_name(const Trust& t) {
  std::string s;
  for (int f = 0; f < 2 * kFamilies; ++f)
    s += (f == kFamilies ? " / " : f ? "," : "") + (t[f] < 0 ? std::string("var") : std::to_string(t[f]));
  return s;
}
Table make_table(const std::vector<const codec::GeometryModelTally*>& ts, const Trust& trust, bool pooled, int cap = 32) {
  Table t;
  for (int fr = 0; fr < 2; ++fr) {
    t.p[fr].assign(kSlots, 0);
    t.n[fr].assign(kSlots, 0);
    for (std::size_t s = 0; s < kSlots; ++s) {
      double spn = 0, sppn = 0, sn = 0, meshes = 0;
      for (const auto* m : ts)
        for (int f = 0; f < 2; ++f) {
          if (!pooled && f != fr) continue;
          if (m->sum_n[f].empty() || m->sum_n[f][s] == 0) continue;
          spn += m->sum_pn[f][s], sppn += m->sum_ppn[f][s], sn += m->sum_n[f][s], meshes += 1;
        }
      if (sn < 4) continue;  // (nearly) unused in training: no prior
      const double p = spn / sn;
      t.p[fr][s] = static_cast<std::uint16_t>(std::clamp(std::lround(p * 4096.0), 16l, 4080l));
      int n = trust[static_cast<std::size_t>(codec::geometry_prior_family(s) + kFamilies * fr)];
      if (n < 0) {
        // Between-mesh variance of the per-mesh final probability (each mesh weighted by its update count).
        const double var = std::max(sppn / sn - p * p, 1e-6);
        n = meshes < 2 ? 0 : static_cast<int>(std::clamp(p * (1 - p) / var - 1.0, 0.0, static_cast<double>(cap)));
      }
      t.n[fr][s] = static_cast<std::uint8_t>(n);
    }
  }
  return t;
}

void write_header(const std::string& path, const Table& t, const std::string& how, std::size_t meshes) {
  std::ofstream f(path);
  f << "// Trained priors of the geometry models (codec/prediction.cpp, docs/format.md §7): part of the format.\n"
       "// Generated by bench/train_priors.cpp -- do not edit. "
    << how << ", " << meshes
    << " training meshes\n"
       "// from CGAL's data/meshes (none of the dev corpus or its near-duplicates; list in docs/format.md §7).\n"
       "// kP[frame][slot]: the probability of a 0 times 4096 (0: no prior, p = 1/2); kN: the initial update count.\n"
       "#pragma once\n\n#include <cstdint>\n\nnamespace tessera::codec::geometry_priors {\n\n";
  auto dump = [&](const char* name, const char* type, auto const& a) {
    f << "inline constexpr " << type << " " << name << "[2][" << kSlots << "] = {\n";
    for (int fr = 0; fr < 2; ++fr) {
      f << "    {";
      for (std::size_t s = 0; s < kSlots; ++s) f << (s % 24 ? "," : (s ? ",\n     " : "")) << static_cast<unsigned>(a[fr][s]);
      f << "},\n";
    }
    f << "};\n";
  };
  dump("kP", "std::uint16_t", t.p);
  dump("kN", "std::uint8_t", t.n);
  f << "\n}  // namespace tessera::codec::geometry_priors\n";
}

std::size_t total(const std::vector<Problem>& set, const codec::GeometryPriors* pri, std::vector<std::size_t>* per = nullptr) {
  std::size_t sum = 0;
  for (const auto& pr : set) {
    const std::size_t b = geometry_bytes(pr, pri);
    if (per) per->push_back(b);
    sum += b;
  }
  return sum;
}

}  // namespace

int main(int argc, char** argv) {
  std::string out, n0_arg;
  std::vector<std::string> train;
  std::vector<std::pair<std::string, std::vector<std::string>>> evals;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--out" && i + 1 < argc) out = argv[++i];
    else if (a == "--n0" && i + 1 < argc) n0_arg = argv[++i];
    else if (a == "--eval" && i + 1 < argc) evals.push_back({argv[++i], {}});
    else if (evals.empty()) train.push_back(a);
    else evals.back().second.push_back(a);
  }
  if (out.empty() || train.size() < 2) {
    std::fprintf(stderr, "usage: train_priors --out HEADER [--n0 N|var] TRAIN.off... [--eval NAME FILE.off...]...\n");
    return 2;
  }
  std::vector<Problem> tr;
  for (const auto& f : train) {
    Problem pr;
    if (load(f, pr)) tr.push_back(std::move(pr));
  }
  const auto tt = tallies(tr);
  // Two-fold cross-validation (even / odd training meshes): geometry bytes of each half under the table fitted
  // on the other half.
  auto cv = [&](const Trust& trust, bool pooled) {
    std::size_t sum = 0;
    for (int fold = 0; fold < 2; ++fold) {
      std::vector<const codec::GeometryModelTally*> fit;
      for (std::size_t i = 0; i < tr.size(); ++i)
        if (static_cast<int>(i % 2) == fold) fit.push_back(&tt[i]);
      const Table t = make_table(fit, trust, pooled);
      const auto v = t.view();
      for (std::size_t i = 0; i < tr.size(); ++i)
        if (static_cast<int>(i % 2) != fold) sum += geometry_bytes(tr[i], &v);
    }
    return sum;
  };
  std::size_t cv_none = 0;
  for (const auto& pr : tr) cv_none += geometry_bytes(pr, nullptr);
  std::printf("cross-validation (training set, %zu meshes): geometry bytes, no prior %zu\n", tr.size(), cv_none);
  struct Cand { std::string name; Trust trust; bool pooled; };
  std::vector<Cand> cands;
  for (int n : {0, 1, 2, 3, 4, 6, 8, 12, 16}) cands.push_back({"n0=" + std::to_string(n), uniform(n), false});
  cands.push_back({"n0=var", uniform(-1), false});
  cands.push_back({"n0=var,pooled", uniform(-1), true});
  cands.push_back({"n0=1,pooled", uniform(1), true});
  auto report = [&](const std::string& name, std::size_t b) {
    std::printf("  %-32s %zu (%+.2f %%)\n", name.c_str(), b, 100.0 * (double(b) / double(cv_none) - 1));
  };
  std::size_t best = 0, best_bytes = SIZE_MAX;
  for (std::size_t c = 0; c < cands.size(); ++c) {
    const std::size_t b = cv(cands[c].trust, cands[c].pooled);
    report(cands[c].name, b);
    if (b < best_bytes) best_bytes = b, best = c;
  }
  // Per-family trust: coordinate descent from the best uniform one, two rounds.
  if (n0_arg.empty() || n0_arg == "family") {
    Trust t = cands[best].trust;
    const bool pooled = cands[best].pooled;
    for (int round = 0; round < 2; ++round)
      for (int f = 0; f < 2 * kFamilies; ++f)
        for (int n : {0, 1, 2, 3, 4, 6, 8, 12, -1}) {
          if (n == t[f]) continue;
          Trust u = t;
          u[f] = n;
          if (const std::size_t b = cv(u, pooled); b < best_bytes) best_bytes = b, t = u;
        }
    cands.push_back({"family " + trust_name(t), t, pooled});
    best = cands.size() - 1;
    report(cands[best].name, best_bytes);
  }
  if (!n0_arg.empty() && n0_arg != "family")
    for (std::size_t c = 0; c < cands.size(); ++c)
      if (cands[c].name == "n0=" + n0_arg) best = c;
  std::vector<const codec::GeometryModelTally*> all;
  for (const auto& t : tt) all.push_back(&t);
  std::vector<Table> tables;
  for (const auto& c : cands) tables.push_back(make_table(all, c.trust, c.pooled));
  for (const auto& [name, files] : evals) {
    std::vector<Problem> set;
    for (const auto& f : files) {
      Problem pr;
      if (load(f, pr)) set.push_back(std::move(pr));
    }
    std::vector<std::size_t> none_per, best_per;
    const std::size_t none = total(set, nullptr, &none_per);
    std::printf("eval %s (%zu meshes): geometry bytes, no prior %zu, library %zu\n", name.c_str(), set.size(), none,
                [&] { std::size_t s = 0; for (auto& p : set) s += p.geometry_bytes; return s; }());
    for (std::size_t c = 0; c < cands.size(); ++c) {
      const auto v = tables[c].view();
      std::vector<std::size_t> per;
      const std::size_t b = total(set, &v, &per);
      if (c == best) best_per = per;
      std::printf("  %-32s %zu (%+.2f %%)\n", cands[c].name.c_str(), b, 100.0 * (double(b) / double(none) - 1));
    }
    for (std::size_t i = 0; i < set.size(); ++i)
      std::printf("    %-28s %7zu -> %7zu (%+.1f %%)\n", set[i].name.c_str(), none_per[i], best_per[i],
                  100.0 * (double(best_per[i]) / double(none_per[i]) - 1));
  }
  write_header(out, tables[best], "Trust (n0 per family) " + trust_name(cands[best].trust) + (cands[best].pooled ? ", frames pooled" : "") + ", chosen by two-fold cross-validation", tr.size());
  std::printf("wrote %s (%s)\n", out.c_str(), cands[best].name.c_str());
  return 0;
}
