// .tess codec: lossless connectivity (decoded triangle set == input up to the vertex renumbering the encoder
// reports, orientation kept), every coordinate within half a quantization step, on generated meshes with known
// topology, awkward inputs (non-manifold, holes, isolated vertices, duplicate/degenerate faces, empty) and the
// dev corpus; plus decoder safety on every prefix and on random byte flips.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include <unistd.h>

#include "codec_test_util.h"
#include "tessera/codec/codec.h"
#include "tessera/codec/container.h"
#include "tessera/codec/edgebreaker/conn_priors.h"
#include "tessera/codec/edgebreaker/edgebreaker.h"
#include "tessera/codec/quantization.h"
#include "tessera/codec/verify.h"
#include "tessera/core/generators.h"
#include "tessera/io/mesh_io.h"

using namespace tessera;
using tessera::testing::as_bytes;

namespace {

// Encodes, decodes and checks decoded == input up to the reported renumbering. Returns the stats.
EncodeStats round_trip(const Mesh& in, int bits = 12) {
  return tessera::testing::round_trip_with(in, tessera::testing::codec_options(CodecId::kEdgebreaker, bits));
}

Mesh with_isolated(Mesh m, int n) {
  for (int i = 0; i < n; ++i) m.add_vertex({0.1f * static_cast<float>(i), 2.0f, -1.0f});
  return m;
}

}  // namespace

TEST(Codec, EmptyMesh) {
  Mesh m;
  const auto st = round_trip(m);
  EXPECT_EQ(st.vertices, 0u);
}

TEST(Codec, OnlyIsolatedVertices) { round_trip(with_isolated(Mesh{}, 5)); }

TEST(Codec, OneTriangle) {
  Mesh m;
  m.add_vertex({0, 0, 0}), m.add_vertex({1, 0, 0}), m.add_vertex({0, 1, 0});
  m.add_triangle(0, 1, 2);
  round_trip(m);
}

TEST(Codec, Icosphere) {
  const auto st = round_trip(gen::icosphere(4));
  EXPECT_EQ(st.vertices, 2562u);
  // Regular closed mesh: Edgebreaker with context coding stays well under 2 bits/vertex.
  EXPECT_LT(static_cast<double>(st.connectivity_bits) / static_cast<double>(st.vertices), 2.0);
}

// The valence-aware symbol coder: on a closed mesh where every vertex has valence 6 the valences cost almost
// nothing and every L/R/E is forced by them, so only the C-vs-S/M decisions are left (a torus needs an M); the
// 12 valence-5 vertices of an icosphere cost a few bits each.
TEST(Codec, RegularMeshesCostAlmostNothing) {
  const auto torus = round_trip(gen::torus(64, 32));
  EXPECT_EQ(torus.vertices, 64u * 32u);
  const double torus_bpv = static_cast<double>(torus.connectivity_bits) / static_cast<double>(torus.vertices);
  const auto ico = round_trip(gen::icosphere(5));
  const double ico_bpv = static_cast<double>(ico.connectivity_bits) / static_cast<double>(ico.vertices);
  EXPECT_LT(torus_bpv, 0.2);  // measured 0.125: 32 bytes, mostly the sections' fixed costs
  EXPECT_LT(ico_bpv, 0.06);   // measured 0.037
}

TEST(Codec, TorusAndGenusSurfaces) {
  round_trip(gen::torus(24, 12));
  for (int g : {0, 1, 2, 5}) round_trip(gen::genus_surface(g, 3));
}

// The geometry coder's rotated residual frame and blend at the extremes: a sphere with heavy noise (large
// residuals, normals in every direction) and a tiny one at 24 bits, and the same at 3 bits (nearly flat codes).
TEST(Codec, NoisySphereAllBitDepths) {
  Mesh m = gen::icosphere(3);
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> noise(-0.05f, 0.05f);
  for (auto& p : m.mutable_positions())
    for (int k = 0; k < 3; ++k) p[k] += noise(rng);
  for (int b : {3, 12, 24}) round_trip(m, b);
  Mesh tiny = gen::icosphere(2);
  for (auto& p : tiny.mutable_positions())
    for (int k = 0; k < 3; ++k) p[k] = 1000.0f + 1e-3f * p[k];
  round_trip(tiny, 24);
}

TEST(Codec, GridWithBoundary) { round_trip(gen::grid(30, 20)); }

// Many holes (every 7th face of a grid removed, several holes sharing a vertex): the dummy vertices are flagged in
// the connectivity stream (format §6), which must find every one of them.
TEST(Codec, GridWithManyHoles) {
  const Mesh grid = gen::grid(40, 30);
  Mesh m;
  for (std::uint32_t v = 0; v < grid.num_vertices(); ++v) m.add_vertex(grid.position(VertexId(v)));
  std::size_t kept = 0;
  for (std::uint32_t f = 0; f < grid.num_faces(); ++f) {
    if (f % 7 == 3) continue;
    const auto t = grid.triangle(FaceId(f));
    m.add_triangle(t[0], t[1], t[2]);
    ++kept;
  }
  ASSERT_EQ(m.num_faces(), kept);
  const auto st = round_trip(m);
  EXPECT_EQ(st.vertices, grid.num_vertices());
  EXPECT_EQ(st.faces, kept);
}

// High genus: one S and one M per handle, whose offsets count only split candidates (format §6).
TEST(Codec, HighGenusSurfaces) {
  for (int g : {12, 40}) {
    const Mesh m = gen::genus_surface(g, 3);
    const auto st = round_trip(m);
    EXPECT_EQ(st.vertices, m.num_vertices());
  }
}

TEST(Codec, NonManifoldVertexAndEdge) {
  round_trip(gen::two_parts_one_vertex());
  round_trip(gen::fin());
}

TEST(Codec, TriangleSoupManyComponents) { round_trip(gen::triangle_soup(300, 9)); }

TEST(Codec, IsolatedDuplicateAndDegenerateFaces) {
  Mesh m = with_isolated(gen::icosphere(2), 7);
  const auto t0 = m.triangle(FaceId(0));
  m.add_triangle(t0[0], t0[1], t0[2]);          // duplicate face
  m.add_triangle(t0[0], t0[1], t0[2]);          // and again
  m.add_triangle(t0[0], t0[2], t0[1]);          // reversed copy
  m.add_triangle(t0[0], t0[0], t0[1]);          // degenerate (repeated index)
  m.add_triangle(3, 3, 3);                      // fully degenerate
  const std::uint32_t iso = static_cast<std::uint32_t>(m.num_vertices() - 1);
  m.add_triangle(iso, iso, iso - 1);            // degenerate over isolated vertices
  round_trip(m);
}

// An Edgebreaker file's connectivity section and the decode limits from its header.
struct ConnSections {
  Result<codec::ParsedContainer> pc = make_error(ErrorCode::kInternal, "not parsed");
  const codec::SectionView* conn = nullptr;
  codec::eb::DecodeLimits limits;
  std::string file;
  bool from_mesh(const Mesh& m) {
    auto enc = encode_mesh(m);
    if (!enc.ok()) return false;
    file = std::move(*enc);
    pc = codec::parse_container(as_bytes(file));
    if (!pc.ok()) return false;
    conn = pc->find(codec::kSectionConnectivity);
    limits.num_vertices = pc->header.num_vertices;
    limits.num_faces = pc->header.num_faces;
    return conn && pc->sections.size() == 2 && !pc->find(codec::kSectionMeta);
  }
};

// Edgebreaker's counts open the connectivity section (format.md §5): there is no meta section (a file with one,
// i.e. three sections, is rejected), and the counts decode to the exact face split (degenerate faces after the
// traversal's).
TEST(Codec, EdgebreakerCountsInConnectivitySection) {
  Mesh m = with_isolated(gen::fin(), 2);
  m.add_triangle(0, 0, 1);
  ConnSections cs;
  ASSERT_TRUE(cs.from_mesh(m));
  auto c = codec::eb::decode_connectivity(cs.conn->bytes, cs.limits);
  ASSERT_TRUE(c.ok()) << c.error().message;
  EXPECT_EQ(c->manifold_faces, m.num_faces() - 1);
  EXPECT_EQ(c->corners.size(), 3 * m.num_faces());
  const auto* geom = cs.pc->find(codec::kSectionGeometry);
  ASSERT_NE(geom, nullptr);
  auto view = [](const codec::SectionView* s) {
    return std::string_view(reinterpret_cast<const char*>(s->bytes.data()), s->bytes.size());
  };
  const codec::SectionInput three[] = {
      {codec::kSectionMeta, ""}, {codec::kSectionConnectivity, view(cs.conn)}, {codec::kSectionGeometry, view(geom)}};
  const std::string with_meta = codec::write_container(cs.pc->header, three);
  auto bad = decode_mesh(as_bytes(with_meta));
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().code, ErrorCode::kCorrupt);
  const codec::SectionInput two[] = {{codec::kSectionConnectivity, view(cs.conn)}, {codec::kSectionGeometry, view(geom)}};
  EXPECT_EQ(codec::write_container(cs.pc->header, two), cs.file);  // the writer is the encoder's
}

// The decoded opposite table (the geometry pass walks it): every link is symmetric and joins the two corners that
// face the same edge in opposite directions; unlinked corners are exactly the cuts and hole rims. And a header
// count that disagrees with the stream (one face or one vertex more or fewer) is an error, never a mesh.
TEST(Codec, EdgebreakerOppositeTableAndWrongCounts) {
  for (const Mesh& m : {gen::torus(12, 8), gen::grid(9, 7), with_isolated(gen::genus_surface(2, 3), 1)}) {
    ConnSections cs;
    ASSERT_TRUE(cs.from_mesh(m));
    const auto* conn = cs.conn;
    const codec::eb::DecodeLimits& limits = cs.limits;
    auto c = codec::eb::decode_connectivity(conn->bytes, limits);
    ASSERT_TRUE(c.ok()) << c.error().message;
    ASSERT_EQ(c->opposite.size(), 3 * c->manifold_faces);
    std::size_t unlinked = 0;
    for (std::uint32_t x = 0; x < c->opposite.size(); ++x) {
      const std::uint32_t y = c->opposite[x];
      if (y == 0xFFFFFFFFu) {
        ++unlinked;
        continue;
      }
      ASSERT_LT(y, c->opposite.size());
      EXPECT_EQ(c->opposite[y], x);
      // Corner x faces the edge (next(x), prev(x)); y faces the same edge reversed.
      auto at = [&](std::uint32_t k) { return c->corners[k].value; };
      auto nx = [](std::uint32_t k) { return k - k % 3 + (k + 1) % 3; };
      auto pv = [](std::uint32_t k) { return k - k % 3 + (k + 2) % 3; };
      EXPECT_EQ(at(nx(x)), at(pv(y)));
      EXPECT_EQ(at(pv(x)), at(nx(y)));
    }
    EXPECT_LT(unlinked, c->opposite.size());
    for (const auto& [dv, df] : {std::pair<int, int>{0, -1}, {0, 1}, {-1, 0}, {1, 0}}) {
      codec::eb::DecodeLimits wrong = limits;
      wrong.num_vertices = static_cast<std::uint64_t>(static_cast<std::int64_t>(limits.num_vertices) + dv);
      wrong.num_faces = static_cast<std::uint64_t>(static_cast<std::int64_t>(limits.num_faces) + df);
      auto w = codec::eb::decode_connectivity(conn->bytes, wrong);
      ASSERT_FALSE(w.ok()) << "vertices " << dv << " faces " << df;
      EXPECT_TRUE(w.error().code == ErrorCode::kCorrupt || w.error().code == ErrorCode::kTruncated);
    }
  }
}

// The valence mixer's integer squash/stretch (format.md §6): squash is monotone on [-2047, 2047] with
// squash(0) = 2047, and stretch is its inverse from below: squash(stretch(q)) >= q and stretch(squash(x)) <= x.
TEST(Codec, EdgebreakerMixerSquashStretch) {
  EXPECT_EQ(codec::eb::squash(0), 2047);
  EXPECT_EQ(codec::eb::squash(-3000), 0);
  EXPECT_EQ(codec::eb::squash(3000), 4095);
  for (std::int32_t x = -2047; x < 2047; ++x) {
    ASSERT_LE(codec::eb::squash(x), codec::eb::squash(x + 1)) << x;
    ASSERT_LE(codec::eb::kStretch[static_cast<std::size_t>(codec::eb::squash(x))], x) << x;
  }
  for (std::int32_t q = 1; q < 4094; ++q)
    ASSERT_GE(codec::eb::squash(codec::eb::kStretch[static_cast<std::size_t>(q)]), q) << q;
}

// S/M offsets and the stack index below a known bound (OffsetCoder::encode_offset, format.md §6): every j < bound
// round-trips, a bound of 1 codes nothing, j = bound - 1 at a power of two saves the prefix stop bit against the
// unbounded code, and whatever the bytes the decoded value stays below the bound.
TEST(Codec, EdgebreakerBoundedOffsets) {
  using codec::eb::OffsetCoder;
  using U = entropy::UIntModel<32, 2, entropy::WarmBitModel>;
  for (std::uint64_t bound = 1; bound <= 70; ++bound) {
    std::string bytes;
    {
      entropy::RangeEncoder enc(bytes);
      U u;
      for (std::uint32_t j = 0; j < bound; ++j) OffsetCoder::encode_offset(enc, u, j, bound);
      enc.finish();
    }
    entropy::RangeDecoder dec(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
    U u;
    for (std::uint32_t j = 0; j < bound; ++j) ASSERT_EQ(OffsetCoder::decode_offset(dec, u, bound), j) << bound;
    ASSERT_FALSE(dec.overrun());
  }
  auto size_of = [](std::uint32_t j, std::uint64_t bound, int reps) {
    std::string bytes;
    entropy::RangeEncoder enc(bytes);
    U u;
    for (int i = 0; i < reps; ++i) OffsetCoder::encode_offset(enc, u, j, bound);
    enc.finish();
    return bytes.size();
  };
  EXPECT_EQ(size_of(0, 1, 1000), size_of(0, 1, 0));
  EXPECT_LT(size_of(15, 16, 200), size_of(15, OffsetCoder::kUnbounded, 200));
  std::mt19937 rng(7);
  for (int t = 0; t < 200; ++t) {
    std::vector<std::uint8_t> noise(64);
    for (auto& b : noise) b = static_cast<std::uint8_t>(rng());
    entropy::RangeDecoder dec(noise.data(), noise.size());
    U u;
    const std::uint64_t bound = 1 + rng() % 70;
    for (int i = 0; i < 50; ++i) ASSERT_LT(OffsetCoder::decode_offset(dec, u, bound), bound);
  }
}

// The trained priors (conn_priors.h) have one entry per model ConnModels visits, in range; the default encoder
// starts from them: encoding from apply_priors' state gives the same stream, from the 1/2 start a different one.
TEST(Codec, EdgebreakerPriorTablesMatchTheModels) {
  codec::eb::ConnModels m;
  std::size_t nb = 0, nw = 0;
  m.visit([&](entropy::WarmBitModel&) { ++nb; }, [&](std::int32_t&) { ++nw; });
  ASSERT_EQ(codec::eb::priors::kBits.size(), nb);
  ASSERT_EQ(codec::eb::priors::kWeights.size(), nw);
  for (const std::int8_t x : codec::eb::priors::kBits) ASSERT_GE(x, -127);
  for (const std::int32_t w : codec::eb::priors::kWeights) ASSERT_LE(std::abs(w), codec::eb::MixedBit<1>::kMaxWeight);
  codec::eb::apply_priors(m);
  std::size_t moved = 0;
  m.visit([&](entropy::WarmBitModel& b) { moved += b.p0() != entropy::kProbOne / 2 && b.n == 0; },
          [](std::int32_t&) {});
  EXPECT_GT(moved, nb / 4);
  const Mesh mesh = gen::torus(24, 16);
  const auto quant = codec::Quantizer::fit(mesh.positions(), 12);
  auto by_default = codec::eb::encode(mesh, quant);
  auto from_priors = codec::eb::encode(mesh, quant, 1, m);
  codec::eb::ConnModels flat;
  auto from_half = codec::eb::encode(mesh, quant, 1, flat);
  ASSERT_TRUE(by_default.ok() && from_priors.ok() && from_half.ok());
  EXPECT_EQ(by_default->connectivity, from_priors->connectivity);
  EXPECT_NE(by_default->connectivity, from_half->connectivity);
}

TEST(Codec, InconsistentOrientationIsKept) {
  Mesh m = gen::grid(6, 6);
  // Flip every other face: each flipped face keeps its own orientation after the round trip.
  Mesh flipped;
  for (auto p : m.positions()) flipped.add_vertex(p);
  for (std::size_t f = 0; f < m.num_faces(); ++f) {
    auto t = m.triangle(FaceId(static_cast<std::uint32_t>(f)));
    if (f % 2) flipped.add_triangle(t[0], t[2], t[1]);
    else flipped.add_triangle(t[0], t[1], t[2]);
  }
  round_trip(flipped);
}

TEST(Codec, CoincidentVerticesAndFlatMesh) {
  Mesh m;
  for (int i = 0; i < 6; ++i) m.add_vertex({1, 1, 1});
  m.add_triangle(0, 1, 2), m.add_triangle(2, 1, 3), m.add_triangle(3, 4, 5);
  round_trip(m);
}

TEST(Codec, BitsRangeAndMaxError) {
  const Mesh m = gen::torus(16, 8);
  for (int b : {1, 2, 8, 16, 24}) round_trip(m, b);
  EncodeOptions opt;
  opt.max_error = 1e-3;
  EncodeStats st;
  auto enc = encode_mesh(m, opt, &st);
  ASSERT_TRUE(enc.ok());
  EXPECT_LE(st.max_error, 1e-3);
  const auto q = codec::Quantizer::fit(m.positions(), st.bits - 1);
  EXPECT_GT(q.max_error(m.positions()), 1e-3) << "a smaller bit count would already do";
  opt.max_error = -1;
  opt.bits = 25;
  EXPECT_FALSE(encode_mesh(m, opt).ok());
}

TEST(Codec, RejectsQuads) { EXPECT_EQ(encode_mesh(gen::cube_quads()).error().code, ErrorCode::kUnsupported); }

TEST(Codec, DevCorpusRoundTrip) {
  const std::filesystem::path dir = TESSERA_DATA_DIR;
  if (!std::filesystem::exists(dir / "bunny00.off")) GTEST_SKIP() << "no dev corpus at " << dir;
  const bool sanitizer = std::getenv("TESSERA_SANITIZER_BUILD") != nullptr;
  for (const char* name : {"bunny00", "fandisk", "mannequin-devil", "elephant-with-holes", "bones", "cheese", "knot1",
                           "horizons", "mushroom", "cow", "camel"}) {
    if (sanitizer && std::string(name) != "bunny00" && std::string(name) != "elephant-with-holes") continue;
    auto m = read_mesh((dir / (std::string(name) + ".off")).string());
    ASSERT_TRUE(m.ok()) << name << ": " << m.error().message;
    SCOPED_TRACE(name);
    round_trip(*m);
  }
}

// At 20 bits the residual lengths reach past the mixed positions (the geometry coder mixes length decisions
// 0..11 and the mantissas of lengths below 12 only): both paths, in the world frame with snap (cheese) and in
// the rotated frame (bunny00), must round-trip.
TEST(Codec, DevCorpusRoundTripLongResiduals) {
  const std::filesystem::path dir = TESSERA_DATA_DIR;
  if (!std::filesystem::exists(dir / "bunny00.off")) GTEST_SKIP() << "no dev corpus at " << dir;
  for (const char* name : {"cheese", "bunny00"}) {
    auto m = read_mesh((dir / (std::string(name) + ".off")).string());
    ASSERT_TRUE(m.ok()) << name << ": " << m.error().message;
    SCOPED_TRACE(name);
    const EncodeStats st = round_trip(*m, 20);
    // About 8 bits per coordinate more than at 12 bits: well above 12 bits per vertex of geometry.
    EXPECT_GT(static_cast<double>(st.geometry_bits) / static_cast<double>(m->num_vertices()), 24.0);
  }
}

TEST(CodecSafety, EveryPrefixFailsCleanly) {
  Mesh m = with_isolated(gen::genus_surface(1, 1), 2);
  m.add_triangle(0, 0, 1);
  auto enc = encode_mesh(m);
  ASSERT_TRUE(enc.ok());
  const auto bytes = as_bytes(*enc);
  for (std::size_t n = 0; n < bytes.size(); ++n) {
    for (bool verify : {true, false}) {
      DecodeOptions o;
      o.verify_checksum = verify;
      auto d = decode_mesh(bytes.subspan(0, n), o);
      EXPECT_FALSE(d.ok()) << "prefix of " << n << " bytes decoded";
    }
  }
  EXPECT_TRUE(decode_mesh(bytes).ok());
}

TEST(CodecSafety, RandomByteFlipsGiveErrorOrValidMesh) {
  Mesh m = with_isolated(gen::genus_surface(2, 1), 3);
  m.add_triangle(0, 0, 1);
  auto enc = encode_mesh(m);
  ASSERT_TRUE(enc.ok());
  std::mt19937_64 rng(12345);
  int decoded = 0, checksum_rejects = 0, checked = 0;
  const int trials = std::getenv("TESSERA_SANITIZER_BUILD") ? 1500 : 4000;
  for (int i = 0; i < trials; ++i) {
    std::string b = *enc;
    const int flips = 1 + static_cast<int>(rng() % 4);
    for (int k = 0; k < flips; ++k) b[rng() % b.size()] ^= static_cast<char>(1 + rng() % 255);
    if (b == *enc) continue;  // two flips of one byte that cancel: nothing to catch
    DecodeOptions o;
    o.verify_checksum = (i % 4 == 0);
    checked += o.verify_checksum;
    auto d = decode_mesh(as_bytes(b), o);
    if (d.ok()) {
      ++decoded;
      EXPECT_TRUE(d->validate().ok());
    } else if (o.verify_checksum) {
      ++checksum_rejects;
    }
  }
  EXPECT_GT(checked, trials / 5);
  EXPECT_EQ(checksum_rejects, checked) << "the CRC must catch every flip";
  (void)decoded;
}

namespace {

struct RunResult {
  int status = -1;
  std::string out;
};

RunResult run(const std::string& args) {
  RunResult r;
  const std::string cmd = std::string(TESSERA_BINARY) + " " + args;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  char buf[4096];
  std::size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
  r.status = pclose(p);
  return r;
}

}  // namespace

TEST(CodecCli, EncodeDecodeJsonKeysAndCleanFailure) {
  const auto tmp = std::filesystem::temp_directory_path() / ("tessera_codec_cli_" + std::to_string(::getpid()));
  std::filesystem::create_directories(tmp);
  Mesh m = gen::torus(12, 6);
  ASSERT_TRUE(write_mesh((tmp / "t.off").string(), m).ok());
  const std::string in = (tmp / "t.off").string(), tess = (tmp / "t.tess").string(), out = (tmp / "o.ply").string();
  auto e = run("encode " + in + " -o " + tess + " --bits 10 --json");
  ASSERT_EQ(e.status, 0) << e.out;
  for (const char* key : {"\"vertices\"", "\"faces\"", "\"bits\"", "\"bytes\"", "\"bits_per_vertex\"",
                          "\"connectivity_bits\"", "\"geometry_bits\"", "\"header_bytes\"", "\"max_error\"",
                          "\"seconds\""})
    EXPECT_NE(e.out.find(key), std::string::npos) << key << " missing in " << e.out;
  EXPECT_NE(e.out.find("\"vertices\": 72"), std::string::npos) << e.out;
  EXPECT_EQ(std::filesystem::file_size(tess), std::stoull(e.out.substr(e.out.find("\"bytes\": ") + 9)));
  auto d = run("decode " + tess + " -o " + out + " --json --repeat 3");
  ASSERT_EQ(d.status, 0) << d.out;
  for (const char* key : {"\"vertices\": 72", "\"faces\": 144", "\"seconds\""})
    EXPECT_NE(d.out.find(key), std::string::npos) << key << " missing in " << d.out;
  auto back = read_mesh(out);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->num_faces(), 144u);
  auto me = run("encode " + in + " -o " + tess + " --max-error 0.01 --json");
  ASSERT_EQ(me.status, 0);
  // A corrupt file: non-zero exit, no output file.
  {
    std::FILE* f = std::fopen(tess.c_str(), "r+b");
    ASSERT_NE(f, nullptr);
    std::fseek(f, 50, SEEK_SET);
    std::fputc(0x5A, f);
    std::fclose(f);
  }
  const std::string out2 = (tmp / "o2.ply").string();
  auto bad = run("decode " + tess + " -o " + out2 + " 2>/dev/null");
  EXPECT_NE(bad.status, 0);
  EXPECT_FALSE(std::filesystem::exists(out2));
  std::filesystem::remove_all(tmp);
}

// The committed fuzz seeds must still be valid streams of the current format (else the fuzzer starts from
// garbage and never reaches the section decoders). Regenerate with fuzz/seeds/make_decode_seeds.sh.
TEST(CodecSafety, FuzzSeedsDecode) {
  const std::filesystem::path dir = std::filesystem::path(TESSERA_SOURCE_DIR) / "fuzz/seeds/fuzz_decode";
  int n = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() != ".tess") continue;
    auto bytes = read_file(entry.path().string());
    ASSERT_TRUE(bytes.ok()) << bytes.error().message;
    const auto* p = reinterpret_cast<const std::uint8_t*>(bytes->data());
    auto m = decode_mesh(std::span<const std::uint8_t>(p, bytes->size()));
    EXPECT_TRUE(m.ok()) << entry.path() << ": " << (m.ok() ? "" : m.error().message);
    ++n;
  }
  EXPECT_GE(n, 5);
}

// The section table (docs/format.md §2): ids and LEB128 sizes, the last section taking the rest of the file.
TEST(Container, SectionTableRoundTripsAndRejectsBadTables) {
  codec::ContainerHeader h;
  h.num_vertices = 3;
  h.bits = 12;
  const std::size_t fixed = codec::kFixedHeaderBytes + 3;  // + V = 3 and F = 0 as one-byte varints + the count
  const std::string big(300, 'x');  // a two-byte size varint
  const std::vector<std::vector<codec::SectionInput>> cases = {
      {}, {{3, ""}}, {{1, ""}, {2, big}, {3, "geom"}}, {{1, "a"}, {2, ""}, {3, ""}}};
  for (const auto& sections : cases) {
    const std::string file = codec::write_container(h, sections);
    std::size_t payload = 0;
    for (const auto& s : sections) payload += s.bytes.size();
    std::size_t table = 0;
    for (std::size_t i = 0; i < sections.size(); ++i) table += 1 + (i + 1 < sections.size() ? (sections[i].bytes.size() >= 128 ? 2 : 1) : 0);
    EXPECT_EQ(file.size(), fixed + table + payload);
    auto pc = codec::parse_container(as_bytes(file));
    ASSERT_TRUE(pc.ok()) << pc.error().message;
    EXPECT_EQ(pc->header_bytes, fixed + table);
    ASSERT_EQ(pc->sections.size(), sections.size());
    for (std::size_t i = 0; i < sections.size(); ++i) {
      EXPECT_EQ(pc->sections[i].id, sections[i].id);
      EXPECT_EQ(std::string(reinterpret_cast<const char*>(pc->sections[i].bytes.data()), pc->sections[i].bytes.size()),
                sections[i].bytes);
    }
    // Every proper prefix is an error (a cut table or middle section: kTruncated; a cut last section: the CRC).
    for (std::size_t n = 0; n < file.size(); ++n)
      EXPECT_FALSE(codec::parse_container(as_bytes(file.substr(0, n))).ok()) << n;
  }
  // Without the checksum: a middle section larger than the file is kTruncated, a 11-byte varint kCorrupt,
  // a repeated id kCorrupt, a trailing byte after zero sections kCorrupt.
  std::string file = codec::write_container(h, cases[2]);
  std::string cut = file.substr(0, fixed + 10);
  auto e = codec::parse_container(as_bytes(cut), false);
  ASSERT_FALSE(e.ok());
  EXPECT_EQ(e.error().code, ErrorCode::kTruncated);
  std::string longvar = file.substr(0, fixed + 1) + std::string(11, '\x80') + "\x01" + std::string(20, 'y');
  e = codec::parse_container(as_bytes(longvar), false);
  ASSERT_FALSE(e.ok());
  EXPECT_EQ(e.error().code, ErrorCode::kCorrupt);
  std::string dup = file;
  dup[fixed + 2] = 1;  // the connectivity entry's id := the meta entry's
  e = codec::parse_container(as_bytes(dup), false);
  ASSERT_FALSE(e.ok());
  EXPECT_EQ(e.error().code, ErrorCode::kCorrupt);
  std::string trailing = codec::write_container(h, cases[0]) + "z";
  e = codec::parse_container(as_bytes(trailing), false);
  ASSERT_FALSE(e.ok());
  EXPECT_EQ(e.error().code, ErrorCode::kCorrupt);
}

// The counts (docs/format.md §1): LEB128 varints up to 2^32 - 1; a larger value or an 11-byte varint is
// kCorrupt, a header cut inside them or before the section count kTruncated; the CRC covers them.
TEST(Container, CountVarintsRoundTripAndAreChecked) {
  codec::ContainerHeader h;
  h.bits = 16;
  h.origin = {1.5f, -2.0f, 0.25f};
  h.side = 3.0f;
  const codec::SectionInput one[] = {{3, "geometry"}};
  for (const auto& [nv, nf] : {std::pair<std::uint32_t, std::uint32_t>{0, 0}, {127, 128}, {16384, 0xFFFFFFFFu}}) {
    h.num_vertices = nv;
    h.num_faces = nf;
    const std::string file = codec::write_container(h, one);
    auto pc = codec::parse_container(as_bytes(file));
    ASSERT_TRUE(pc.ok()) << pc.error().message;
    EXPECT_EQ(pc->header.num_vertices, nv);
    EXPECT_EQ(pc->header.num_faces, nf);
    EXPECT_EQ(pc->header.bits, 16);
    EXPECT_EQ(pc->header.side, 3.0f);
    for (std::size_t n = codec::kFixedHeaderBytes; n < pc->header_bytes; ++n) {
      auto e = codec::parse_container(as_bytes(file.substr(0, n)), false);
      ASSERT_FALSE(e.ok()) << n;
      EXPECT_EQ(e.error().code, ErrorCode::kTruncated) << n;
    }
    std::string flipped = file;
    flipped[codec::kFixedHeaderBytes] ^= 1;  // V's first byte: the CRC catches it
    auto e = codec::parse_container(as_bytes(flipped));
    ASSERT_FALSE(e.ok());
    EXPECT_EQ(e.error().code, ErrorCode::kCorrupt);
  }
  std::string big = codec::write_container(h, one).substr(0, codec::kFixedHeaderBytes);
  big += std::string("\x80\x80\x80\x80\x10", 5) + "\x00\x01\x03geometry";  // V = 2^32
  auto e = codec::parse_container(as_bytes(big), false);
  ASSERT_FALSE(e.ok());
  EXPECT_EQ(e.error().code, ErrorCode::kCorrupt);
  std::string longvar = big.substr(0, codec::kFixedHeaderBytes) + std::string(11, '\x80') + "\x01\x00\x01\x03geometry";
  e = codec::parse_container(as_bytes(longvar), false);
  ASSERT_FALSE(e.ok());
  EXPECT_EQ(e.error().code, ErrorCode::kCorrupt);
}
