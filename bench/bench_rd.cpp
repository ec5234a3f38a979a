// bench_rd: rate–distortion of tessera's progressive stream against the best Draco file of at most as many bytes.
//
// For every mesh: the progressive .tess file (12 bits by default) is encoded once; every batch boundary is a
// point (bytes of the prefix that decodes to that level of detail, symmetric Hausdorff distance of that mesh to
// the original). The peers' points are Draco 1.5.5 files (cl 10, edgebreaker) of the full mesh at every
// quantization from 4 to 16 bits, and of meshopt_simplify results (meshoptimizer 0.18, target_error 1, i.e. no
// error cap; unreferenced vertices removed before Draco sees them) at 50 % … 0.2 % of the faces, each at 6 … 14
// bits. "Best Draco at B bytes" is the smallest distance among the peer files of at most B bytes (the lower
// envelope). All distances: metric::measure_distance (Metro sampling, 3 samples per face each way, no bounds),
// decoded mesh vs the original float mesh, relative to the original's bounding-box diagonal.
// At 1 %, 5 % and 25 % of the progressive stream's bytes, the prefix (the last complete batch within that many
// bytes) is compared with the best Draco file of at most that many bytes.
//
// Writes DIR/rd_<mesh>.csv (both curves), DIR/rd.md (the table) and, when gnuplot is on PATH, DIR/rd_<mesh>.png.
// Usage: bench_rd [DATA_DIR] [--meshes bunny00,fandisk] [--bits Q] [--coarse F] [--coarse-small F] [--small-share S]
//                 [--quantile F] [--bound-quantile F] [--batches N] [--base-share S] [--peer-cache DIR] [--out DIR]
// (--coarse: ProgressiveOptions::coarse_step_fraction, 0 = every LOD at full precision; --coarse-small /
// --small-share: coarse_small_fraction / small_lod_share; --quantile: cost_quantile; --bound-quantile:
// bound_quantile (the distance veto; 0 = off); --batches: max_batches;
// --base-share: base_share, 0 = the base is what the simplification leaves;
// --peer-cache: read the Draco points from DIR/peers_<mesh>.csv when it exists, else compute and write them there,
// so that runs comparing tessera settings measure the peers once)
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <meshoptimizer.h>

#ifdef TESSERA_BENCH_HAVE_DRACO
#include <draco/compression/decode.h>
#include <draco/compression/encode.h>
#include <draco/mesh/mesh.h>
#endif

#include "tessera/codec/codec.h"
#include "tessera/codec/progressive/progressive.h"
#include "tessera/core/mesh.h"
#include "tessera/io/mesh_io.h"
#include "tessera/metric/hausdorff.h"

namespace fs = std::filesystem;
using namespace tessera;

namespace {

struct Point {
  std::string what;  // e.g. "draco q12", "meshopt 5% q10", "tessera lod 3"
  double bytes = 0;
  double distance = 0;  // relative to the original's diagonal
  std::uint64_t faces = 0;
};

double rel_hausdorff(const Mesh& original, const Mesh& approx) {
  metric::MeasureOptions o;
  o.tolerance = 0;
  o.samples = 3 * std::max<std::uint64_t>(original.num_faces(), approx.num_faces()) + 1000;
  auto r = metric::measure_distance(original, approx, o);
  if (!r.ok()) return std::numeric_limits<double>::infinity();
  return r->diagonal > 0 ? r->hausdorff / r->diagonal : r->hausdorff;
}

// Drops unreferenced vertices (meshopt_simplify keeps the whole vertex array).
Mesh compact(const Mesh& m) {
  std::vector<std::uint32_t> remap(m.num_vertices(), 0xFFFFFFFFu);
  Mesh out;
  for (std::size_t f = 0; f < m.num_faces(); ++f) {
    std::uint32_t t[3];
    const auto tri = m.triangle(FaceId(static_cast<std::uint32_t>(f)));
    for (int k = 0; k < 3; ++k) {
      std::uint32_t& r = remap[tri[k].value];
      if (r == 0xFFFFFFFFu) {
        r = static_cast<std::uint32_t>(out.num_vertices());
        out.add_vertex(m.position(tri[k]));
      }
      t[k] = r;
    }
    out.add_triangle(t[0], t[1], t[2]);
  }
  return out;
}

#ifdef TESSERA_BENCH_HAVE_DRACO
// Draco cl 10 at `bits`: bytes and the decoded mesh.
bool draco_round_trip(const Mesh& m, int bits, std::size_t& bytes, Mesh& decoded) {
  draco::Mesh dm;
  dm.set_num_points(static_cast<std::uint32_t>(m.num_vertices()));
  draco::GeometryAttribute ga;
  ga.Init(draco::GeometryAttribute::POSITION, nullptr, 3, draco::DT_FLOAT32, false, sizeof(float) * 3, 0);
  const int id = dm.AddAttribute(ga, true, static_cast<std::uint32_t>(m.num_vertices()));
  dm.attribute(id)->buffer()->Write(0, m.positions().data(), m.num_vertices() * sizeof(Vec3f));
  dm.SetNumFaces(m.num_faces());
  for (std::size_t f = 0; f < m.num_faces(); ++f) {
    const auto t = m.triangle(FaceId(static_cast<std::uint32_t>(f)));
    dm.SetFace(draco::FaceIndex(static_cast<std::uint32_t>(f)),
               {draco::PointIndex(t[0].value), draco::PointIndex(t[1].value), draco::PointIndex(t[2].value)});
  }
  draco::Encoder enc;
  enc.SetSpeedOptions(0, 0);
  enc.SetAttributeQuantization(draco::GeometryAttribute::POSITION, bits);
  enc.SetEncodingMethod(draco::MESH_EDGEBREAKER_ENCODING);
  draco::EncoderBuffer buf;
  if (!enc.EncodeMeshToBuffer(dm, &buf).ok()) return false;
  bytes = buf.size();
  draco::DecoderBuffer in;
  in.Init(buf.data(), buf.size());
  draco::Decoder dec;
  auto r = dec.DecodeMeshFromBuffer(&in);
  if (!r.ok()) return false;
  const auto& out = *r.value();
  const draco::PointAttribute* a = out.GetNamedAttribute(draco::GeometryAttribute::POSITION);
  decoded = Mesh{};
  for (std::uint32_t i = 0; i < out.num_points(); ++i) {
    float p[3];
    a->GetMappedValue(draco::PointIndex(i), p);
    decoded.add_vertex({p[0], p[1], p[2]});
  }
  for (std::uint32_t f = 0; f < out.num_faces(); ++f) {
    const auto& face = out.face(draco::FaceIndex(f));
    decoded.add_triangle(face[0].value(), face[1].value(), face[2].value());
  }
  return true;
}
#endif

std::vector<Point> peer_points(const Mesh& mesh) {
  std::vector<Point> pts;
#ifdef TESSERA_BENCH_HAVE_DRACO
  auto add = [&](const Mesh& m, int bits, const std::string& what) {
    std::size_t bytes = 0;
    Mesh dec;
    if (!draco_round_trip(m, bits, bytes, dec)) return;
    pts.push_back({what, static_cast<double>(bytes), rel_hausdorff(mesh, dec), dec.num_faces()});
  };
  for (int q = 4; q <= 16; ++q) add(mesh, q, "draco q" + std::to_string(q));
  std::vector<unsigned> idx(mesh.num_corners());
  for (std::size_t i = 0; i < idx.size(); ++i) idx[i] = mesh.indices()[i].value;
  for (double share : {0.5, 0.25, 0.1, 0.05, 0.02, 0.01, 0.005, 0.002}) {
    const std::size_t target = 3 * std::max<std::size_t>(4, static_cast<std::size_t>(share * mesh.num_faces()));
    std::vector<unsigned> dst(idx.size());
    float err = 0;
    const std::size_t n = meshopt_simplify(dst.data(), idx.data(), idx.size(), &mesh.positions()[0].x,
                                           mesh.num_vertices(), sizeof(Vec3f), target, 1.0f, 0, &err);
    Mesh s;
    for (const Vec3f& p : mesh.positions()) s.add_vertex(p);
    for (std::size_t i = 0; i + 2 < n; i += 3) s.add_triangle(dst[i], dst[i + 1], dst[i + 2]);
    const Mesh c = compact(s);
    if (c.num_faces() == 0) continue;
    for (int q : {6, 8, 10, 12, 14}) {
      char buf[64];
      std::snprintf(buf, sizeof buf, "meshopt %.1f%% q%d", 100 * share, q);
      add(c, q, buf);
    }
  }
#else
  (void)mesh;
#endif
  return pts;
}

// Lower envelope of the peers: the smallest distance among files of at most `bytes` bytes.
const Point* best_within(const std::vector<Point>& pts, double bytes) {
  const Point* best = nullptr;
  for (const Point& p : pts)
    if (p.bytes <= bytes && (!best || p.distance < best->distance)) best = &p;
  return best;
}

// tessera's curve: one point per level of detail of the progressive stream.
bool tessera_points(const Mesh& mesh, const ProgressiveOptions& opt, std::vector<Point>& pts, double& total_bytes,
                    std::string& err) {
  auto enc = progressive_encode(mesh, opt);
  if (!enc) {
    err = enc.error().message;
    return false;
  }
  total_bytes = static_cast<double>(enc->size());
  const std::span<const std::uint8_t> bytes(reinterpret_cast<const std::uint8_t*>(enc->data()), enc->size());
  auto header = progressive_lods(bytes);
  if (!header) {
    err = header.error().message;
    return false;
  }
  for (std::size_t k = 0; k < header->lods.size(); ++k) {
    auto m = progressive_decode(bytes, static_cast<int>(k));
    if (!m) {
      err = m.error().message;
      return false;
    }
    pts.push_back({"tessera lod " + std::to_string(k), static_cast<double>(header->lods[k].end_offset),
                   rel_hausdorff(mesh, *m), m->num_faces()});
  }
  return true;
}

// The peers' points through a cache file (what,bytes,faces,hausdorff_rel per line); empty `cache`: computed.
std::vector<Point> cached_peer_points(const Mesh& mesh, const std::string& cache) {
  if (!cache.empty()) {
    std::ifstream in(cache);
    std::vector<Point> pts;
    for (std::string line; std::getline(in, line);) {
      std::stringstream ss(line);
      Point p;
      std::string b, f, d;
      if (std::getline(ss, p.what, ',') && std::getline(ss, b, ',') && std::getline(ss, f, ',') && std::getline(ss, d)) {
        p.bytes = std::atof(b.c_str());
        p.faces = std::strtoull(f.c_str(), nullptr, 10);
        p.distance = std::atof(d.c_str());
        pts.push_back(p);
      }
    }
    if (!pts.empty()) return pts;
  }
  std::vector<Point> pts = peer_points(mesh);
  if (!cache.empty()) {
    std::ofstream out(cache);
    out.precision(17);
    for (const Point& p : pts) out << p.what << ',' << p.bytes << ',' << p.faces << ',' << p.distance << '\n';
  }
  return pts;
}

std::string fmt_g(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}

}  // namespace

int main(int argc, char** argv) {
  std::string dir = TESSERA_DATA_DIR, out_dir = "bench-rd";
  std::vector<std::string> names = {"bunny00", "fandisk", "mannequin-devil", "knot1"};
  ProgressiveOptions opt;  // the defaults but for the options given
  std::string peer_cache;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "bench_rd: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--meshes") {
      names.clear();
      std::stringstream ss(next());
      for (std::string n; std::getline(ss, n, ',');) names.push_back(n);
    } else if (a == "--bits") {
      opt.bits = std::atoi(next().c_str());
    } else if (a == "--coarse") {
      opt.coarse_step_fraction = std::atof(next().c_str());
    } else if (a == "--quantile") {
      opt.cost_quantile = std::atof(next().c_str());
    } else if (a == "--coarse-small") {
      opt.coarse_small_fraction = std::atof(next().c_str());
    } else if (a == "--small-share") {
      opt.small_lod_share = std::atof(next().c_str());
    } else if (a == "--bound-quantile") {
      opt.bound_quantile = std::atof(next().c_str());
    } else if (a == "--base-share") {
      opt.base_share = std::atof(next().c_str());
    } else if (a == "--base-drops") {
      opt.base_precision_drops = std::atoi(next().c_str());
    } else if (a == "--no-budgets") {
      opt.budget_shares = {0, 0, 0};
    } else if (a == "--batches") {
      opt.max_batches = static_cast<std::uint32_t>(std::atoi(next().c_str()));
    } else if (a == "--peer-cache") {
      peer_cache = next();
    } else if (a == "--out") {
      out_dir = next();
    } else if (a == "-h" || a == "--help") {
      std::puts("usage: bench_rd [DATA_DIR] [--meshes a,b] [--bits Q] [--coarse F] [--coarse-small F] [--small-share S] "
                "[--quantile F] [--bound-quantile F] [--batches N] [--base-share S] "
                "[--peer-cache DIR] [--out DIR]");
      return 0;
    } else {
      dir = a;
    }
  }
  fs::create_directories(out_dir);
  if (!peer_cache.empty()) fs::create_directories(peer_cache);
  const bool have_gnuplot = std::system("command -v gnuplot >/dev/null 2>&1") == 0;
  std::string md = "| mesh | stream bytes | share | prefix bytes | tessera faces | tessera Hausdorff | best Draco file "
                   "≤ bytes | Draco bytes | Draco Hausdorff | tessera better |\n|---|---:|---:|---:|---:|---:|---|---:|---:|---|\n";
  int wins = 0, cells = 0;
  for (const std::string& name : names) {
    auto mesh = read_mesh(dir + "/" + name + ".off");
    if (!mesh) {
      std::fprintf(stderr, "bench_rd: %s: %s\n", name.c_str(), mesh.error().message.c_str());
      continue;
    }
    std::fprintf(stderr, "bench_rd: %s (%zu faces): peers...\n", name.c_str(), mesh->num_faces());
    const std::vector<Point> peers =
        cached_peer_points(*mesh, peer_cache.empty() ? std::string() : peer_cache + "/peers_" + name + ".csv");
    std::fprintf(stderr, "bench_rd: %s: tessera progressive...\n", name.c_str());
    std::vector<Point> ours;
    double total = 0;
    std::string err;
    if (!tessera_points(*mesh, opt, ours, total, err)) {
      std::fprintf(stderr, "bench_rd: %s: tessera: %s\n", name.c_str(), err.c_str());
      continue;
    }
    {
      std::ofstream csv(out_dir + "/rd_" + name + ".csv");
      csv << "series,what,bytes,faces,hausdorff_rel\n";
      for (const Point& p : ours) csv << "tessera," << p.what << ',' << p.bytes << ',' << p.faces << ',' << p.distance << '\n';
      for (const Point& p : peers) csv << "draco," << p.what << ',' << p.bytes << ',' << p.faces << ',' << p.distance << '\n';
    }
    for (double share : {0.01, 0.05, 0.25}) {
      const double budget = share * total;
      const Point* t = best_within(ours, budget);
      const Point* d = best_within(peers, budget);
      ++cells;
      const bool better = t && (!d || t->distance < d->distance);
      wins += better;
      md += "| " + name + " | " + std::to_string(static_cast<long long>(total)) + " | " + fmt_g(100 * share) + " % | " +
            std::to_string(static_cast<long long>(budget)) + " | " + (t ? std::to_string(t->faces) : "—") + " | " +
            (t ? fmt_g(t->distance) : "— (base mesh larger)") + " | " + (d ? d->what : "none fits") + " | " +
            (d ? std::to_string(static_cast<long long>(d->bytes)) : "—") + " | " + (d ? fmt_g(d->distance) : "—") +
            " | " + (better ? "yes" : "no") + " |\n";
    }
    if (have_gnuplot) {
      // Step curves: tessera's levels, and the peers' lower envelope evaluated at each peer file's size.
      std::vector<Point> env = peers;
      std::sort(env.begin(), env.end(), [](const Point& a, const Point& b) { return a.bytes < b.bytes; });
      const std::string dat = out_dir + "/rd_" + name + ".dat";
      {
        std::ofstream f(dat);
        f << "# tessera: bytes hausdorff_rel\n";
        for (const Point& p : ours) f << p.bytes << ' ' << p.distance << '\n';
        f << "\n\n# draco envelope: bytes hausdorff_rel\n";
        double best = std::numeric_limits<double>::infinity();
        for (const Point& p : env) {
          if (p.distance < best) {
            best = p.distance;
            f << p.bytes << ' ' << best << '\n';
          }
        }
        f << "\n\n# every draco file\n";
        for (const Point& p : env) f << p.bytes << ' ' << p.distance << '\n';
      }
      const std::string gp = out_dir + "/rd_" + name + ".gp";
      {
        std::ofstream f(gp);
        f << "set terminal pngcairo size 900,600 noenhanced\nset output '" << out_dir << "/rd_" << name << ".png'\n"
          << "set logscale xy\nset grid\nset key top right\nset xlabel 'bytes'\n"
          << "set ylabel 'symmetric Hausdorff distance / bounding-box diagonal'\n"
          << "set title '" << name << ": tessera progressive prefixes vs Draco cl10 files'\n"
          << "plot '" << dat << "' index 0 with steps lw 2 title 'tessera --progressive (prefix = last full batch)', "
          << "'' index 1 with steps lw 2 title 'best Draco file of at most that many bytes', "
          << "'' index 2 with points pt 7 ps 0.5 title 'Draco files'\n";
      }
      const std::string cmd = "gnuplot '" + gp + "' 2>/dev/null";
      if (std::system(cmd.c_str()) != 0) std::fprintf(stderr, "bench_rd: gnuplot failed for %s\n", name.c_str());
    }
  }
  md += "\ntessera better in " + std::to_string(wins) + " of " + std::to_string(cells) + " cells\n";
  std::ofstream(out_dir + "/rd.md") << md;
  std::fputs(md.c_str(), stdout);
  return 0;
}
