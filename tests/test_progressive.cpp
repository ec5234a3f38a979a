// The progressive codec (codec/progressive/progressive.h): the full stream is lossless (verify_round_trip), every
// LOD is a valid mesh with the table's counts and the input's topology, LOD distances shrink to 0, the streaming
// decoder fed byte by byte yields the same meshes, every prefix decodes to its last complete LOD or fails
// cleanly, byte flips give an error or a valid mesh. Plus the CLI (encode --progressive, lods, decode --lod).
#include <gtest/gtest.h>

#include "codec_test_util.h"
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "cli_util.h"
#include "tessera/codec/codec.h"
#include "tessera/codec/progressive/progressive.h"
#include "tessera/codec/progressive/progressive_common.h"
#include "tessera/codec/verify.h"
#include "tessera/core/generators.h"
#include "tessera/io/mesh_io.h"
#include "tessera/metric/hausdorff.h"

using namespace tessera;
using tessera::testing::as_bytes;

namespace {

bool sanitizer() { return std::getenv("TESSERA_SANITIZER_BUILD") != nullptr; }

struct Encoded {
  std::string bytes;
  EncodeStats stats;
};

Encoded encode(const Mesh& in, int bits = 12, std::uint64_t samples = 500,
               ProgressiveMethod method = ProgressiveMethod::kCollapse) {
  ProgressiveOptions o;
  o.bits = bits;
  o.method = method;
  o.hausdorff_samples = samples;
  Encoded e;
  auto r = progressive_encode(in, o, &e.stats);
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
  if (r.ok()) e.bytes = std::move(*r);
  return e;
}

// Full decode through decode_mesh is the input up to the reported renumbering.
// samples = 0: no Hausdorff measure (the LOD tests below check those values).
Encoded round_trip(const Mesh& in, int bits = 12, std::uint64_t samples = 0,
                   ProgressiveMethod method = ProgressiveMethod::kCollapse) {
  Encoded e = encode(in, bits, samples, method);
  if (e.bytes.empty()) return e;
  EXPECT_EQ(e.stats.bytes, e.bytes.size());
  auto dec = decode_mesh(as_bytes(e.bytes));
  EXPECT_TRUE(dec.ok()) << (dec.ok() ? "" : dec.error().message);
  if (!dec.ok()) return e;
  auto check = codec::verify_round_trip(in, *dec, e.stats.decoded_to_input, e.stats.bits);
  EXPECT_TRUE(check.ok()) << (check.ok() ? "" : check.error().message);
  return e;
}

Mesh awkward() {
  Mesh m = gen::icosphere(2);
  m.add_triangle(0u, 0u, 1u);  // degenerate
  m.add_triangle(2u, 2u, 2u);
  const auto t = m.triangle(FaceId(5));
  m.add_triangle(t[0], t[1], t[2]);  // duplicate
  m.add_triangle(t[1], t[0], t[2]);  // flipped duplicate
  m.add_vertex({3, 3, 3});           // isolated
  // A fin: three faces on one edge.
  const auto s = m.triangle(FaceId(30));
  const std::uint32_t x = static_cast<std::uint32_t>(m.num_vertices());
  m.add_vertex({2, 2, 2});
  m.add_triangle(s[0].value, s[1].value, x);
  return m;
}

}  // namespace

TEST(Progressive, GeneratedMeshesRoundTrip) {
  for (const Mesh& m : {gen::icosphere(4), gen::torus(40, 16), gen::genus_surface(3, 3), gen::grid(20, 13),
                        gen::two_parts_one_vertex(), gen::fin(), gen::triangle_soup(64, 9), awkward()}) {
    round_trip(m);
  }
  round_trip(gen::icosphere(3), 4);
  round_trip(gen::icosphere(3), 24);
  Mesh empty;
  round_trip(empty);
  Mesh points;
  points.add_vertex({1, 2, 3});
  points.add_vertex({1, 2, 4});
  round_trip(points);
}

// Coarse precision (part B), both methods: with a Hausdorff measure (two passes) and without (mean-edge rule), the coarse LODs
// are on coarser grids, the precision never falls and ends at the stream's bits, every vertex of LOD k sits at a
// cell centre of its grid, and the whole stream is still lossless. With coarse_step_fraction = 0 every LOD is
// at full precision.
TEST(Progressive, CoarseLodsOnCoarserGridsAndLosslessAtTheEnd) {
  for (const ProgressiveMethod method : {ProgressiveMethod::kCollapse, ProgressiveMethod::kRemoval})
  for (const std::uint64_t samples : {std::uint64_t{0}, std::uint64_t{500}}) {
    for (const Mesh& m : {gen::icosphere(4), gen::torus(40, 16), awkward()}) {
      Encoded e = round_trip(m, 12, samples, method);
      auto h = progressive_lods(as_bytes(e.bytes));
      ASSERT_TRUE(h.ok()) << h.error().message;
      const auto& lods = h->lods;
      EXPECT_EQ(lods.back().bits, 12);
      if (m.num_vertices() > 1000) {
        EXPECT_LT(lods[0].bits, 12) << samples << " method " << static_cast<int>(method);
      }
      const codec::Quantizer quant{h->origin, h->side, h->bits};
      for (std::size_t k = 0; k < lods.size(); ++k) {
        SCOPED_TRACE(k);
        if (k > 0) {
          EXPECT_GE(lods[k].bits, lods[k - 1].bits);
        }
        auto d = progressive_decode(as_bytes(e.bytes), static_cast<int>(k));
        ASSERT_TRUE(d.ok()) << d.error().message;
        const int shift = 12 - lods[k].bits;
        for (std::size_t v = 0; v < d->num_vertices(); ++v)
          for (int c = 0; c < 3; ++c) {
            const auto q = static_cast<std::int32_t>(quant.quantize(d->position(VertexId(static_cast<std::uint32_t>(v)))[c], c));
            ASSERT_EQ(q, codec::prog::cell_centre(q >> shift, shift)) << v;
          }
      }
    }
  }
  ProgressiveOptions o;
  o.coarse_step_fraction = 0;
  o.hausdorff_samples = 0;
  auto r = progressive_encode(gen::icosphere(4), o);
  ASSERT_TRUE(r.ok());
  auto h = progressive_lods(as_bytes(*r));
  ASSERT_TRUE(h.ok());
  for (const LodInfo& l : h->lods) EXPECT_EQ(l.bits, 12);
}

// Double cone: a rim of n vertices and two hub vertices of degree n (every face touches a hub). The hubs are never
// collapsed (more than kMaxRing faces), the rim is simplified around them, and the stream is still lossless.
Mesh double_cone(std::uint32_t n) {
  Mesh m;
  m.add_vertex({0, 0, 1});
  m.add_vertex({0, 0, -1});
  for (std::uint32_t i = 0; i < n; ++i) {
    const double a = 6.283185307179586 * i / n;
    m.add_vertex({static_cast<float>(std::cos(a)), static_cast<float>(std::sin(a)), 0.0f});
  }
  for (std::uint32_t i = 0; i < n; ++i) {
    const std::uint32_t j = (i + 1) % n;
    m.add_triangle(0u, 2 + i, 2 + j);
    m.add_triangle(1u, 2 + j, 2 + i);
  }
  return m;
}

TEST(Progressive, RingFrameRotationIsExactAndNormalFirst) {
  // The integer lifting rotation of the ring-position coder: inverse(forward(d)) == d for any normal (including
  // the axes, their negatives and zero) and any residual; and a residual along the normal lands in slot 0.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> un(-1.0, 1.0);
  std::uniform_int_distribution<std::int32_t> ud(-(1 << 24), 1 << 24);
  std::vector<std::array<double, 3>> normals = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1},
                                                {0, 0, -1}, {0, 0, 0}, {-1e-9, 1, 0}};
  for (int i = 0; i < 200; ++i) {
    std::array<double, 3> n = {un(rng), un(rng), un(rng)};
    const double l = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    for (double& x : n) x /= l;
    normals.push_back(n);
  }
  for (const auto& n : normals) {
    const codec::prog::LiftRotation rot(n.data());
    for (int j = 0; j < 50; ++j) {
      const std::int64_t x = ud(rng), y = ud(rng), z = ud(rng);
      const auto s = rot.forward(x, y, z);
      const auto d = rot.inverse(s[0], s[1], s[2]);
      ASSERT_EQ(d[0], x);
      ASSERT_EQ(d[1], y);
      ASSERT_EQ(d[2], z);
    }
    if (n[0] == 0 && n[1] == 0 && n[2] == 0) continue;
    const auto s = rot.forward(std::llround(1000 * n[0]), std::llround(1000 * n[1]), std::llround(1000 * n[2]));
    EXPECT_NEAR(static_cast<double>(s[0]), 1000.0, 3.0);
    EXPECT_LE(std::abs(s[1]) + std::abs(s[2]), 4);
  }
}

TEST(Progressive, RingParallelogramsAreExactOnAPlanarLattice) {
  // A 7 x 7 planar lattice of squares cut along one diagonal (an affine regular triangulation, valence 6 inside)
  // in a tilted plane; the centre vertex is the last id, as a new vertex is. Each of its 6 ring edges has an
  // outer face, and each parallelogram r_i + r_i+1 - o is exactly the centre: pg = centre, spread 0.
  codec::prog::Topo m;
  const int n = 7, centre = 3 * n + 3;
  auto id = [&](int i, int j) {
    const int k = i * n + j;
    return static_cast<std::uint32_t>(k == centre ? n * n - 1 : k == n * n - 1 ? centre : k);
  };
  m.q.resize(n * n);
  m.vf.resize(n * n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) m.q[id(i, j)] = {1000 + 40 * i + 8 * j, 1000 + 40 * j, 1000 + 12 * i + 20 * j};
  for (int i = 0; i + 1 < n; ++i)
    for (int j = 0; j + 1 < n; ++j) {
      m.add_face(id(i, j), id(i + 1, j), id(i + 1, j + 1));
      m.add_face(id(i, j), id(i + 1, j + 1), id(i, j + 1));
    }
  codec::prog::Ring ru;
  ASSERT_TRUE(codec::prog::ring_of(m, n * n - 1, ru));
  ASSERT_EQ(ru.k, 6u);
  const codec::prog::RingFrame fr = codec::prog::ring_frame(m, ru);
  EXPECT_EQ(fr.npg, 6);
  for (int c = 0; c < 3; ++c) EXPECT_EQ(fr.pg[c], static_cast<double>(m.q[n * n - 1][c]));
  EXPECT_EQ(fr.pspread, 0.0);
  // A ring vertex on the lattice's border has no outer face across one of the ring edges of its neighbour.
  codec::prog::Ring rb;
  ASSERT_TRUE(codec::prog::ring_of(m, id(1, 1), rb));
  codec::prog::Topo m2 = m;
  const codec::prog::RingFrame fb = codec::prog::ring_frame(m2, rb);
  EXPECT_LT(fb.npg, 6);
}

TEST(Progressive, CutStartOrderRanksTheCollapsedArcFirst) {
  // A planar, nearly equilateral triangular lattice (all valence 6 inside, edges 40 / 40.3 units) with the
  // half-edge collapse u -> v done by hand: u's faces go to v,
  // the two faces on the edge vanish. v's merged ring has 8 vertices; the split that undoes the collapse moves
  // the 4 faces between the two apexes on u's side. start_order must be a permutation of the 8 starts for every
  // span and put that arc first for the true span: u's former neighbours sit farther from v, the apexes closer.
  const int n = 7;
  auto id = [&](int i, int j) { return static_cast<std::uint32_t>(i * n + j); };
  std::vector<std::array<std::uint32_t, 3>> faces;
  for (int i = 0; i + 1 < n; ++i)
    for (int j = 0; j + 1 < n; ++j) {
      faces.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      faces.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  const std::uint32_t v = id(3, 3), u = id(4, 3);
  codec::prog::Topo m;
  m.q.resize(n * n);
  m.vf.resize(n * n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) m.q[id(i, j)] = {1000 + 40 * i - 20 * j, 1000 + 35 * j, 1000};
  for (auto f : faces) {
    const bool hu = f[0] == u || f[1] == u || f[2] == u, hv = f[0] == v || f[1] == v || f[2] == v;
    if (hu && hv) continue;
    for (auto& x : f)
      if (x == u) x = v;
    m.add_face(f[0], f[1], f[2]);
  }
  codec::prog::Ring r;
  ASSERT_TRUE(codec::prog::ring_of(m, v, r));
  ASSERT_EQ(r.k, 8u);
  // The apexes of the collapsed faces and u's other neighbours.
  const std::uint32_t apex[2] = {id(4, 4), id(3, 2)};
  const std::uint32_t inner[3] = {id(5, 3), id(5, 4), id(4, 2)};
  auto is_in = [](std::uint32_t x, const std::uint32_t* l, int c) { return std::find(l, l + c, x) != l + c; };
  const std::uint32_t delta = 4;
  std::uint32_t a = r.k;
  for (std::uint32_t s = 0; s < r.k; ++s) {
    bool ok = is_in(r.v[s], apex, 2) && is_in(r.v[(s + delta) % r.k], apex, 2);
    for (std::uint32_t j = 1; j < delta; ++j) ok = ok && is_in(r.v[(s + j) % r.k], inner, 3);
    if (ok) a = s;
  }
  ASSERT_LT(a, r.k);
  for (std::uint32_t d = 1; d < r.k; ++d) {
    std::uint32_t order[codec::prog::kMaxRing];
    codec::prog::start_order(m, v, r, d, order);
    std::vector<std::uint32_t> sorted(order, order + r.k);
    std::sort(sorted.begin(), sorted.end());
    for (std::uint32_t s = 0; s < r.k; ++s) EXPECT_EQ(sorted[s], s) << "span " << d;
    if (d == delta) {
      EXPECT_EQ(order[0], a);
    }
  }
  // The split context stays inside the model array whatever the excluded count.
  for (std::uint32_t ex = 0; ex <= r.k; ++ex) EXPECT_LT(codec::prog::split_context(m, v, r, ex), codec::prog::kSplitContexts);
}

TEST(Progressive, SnapFlagRoundTripsBothMethods) {
  // Header flags bit 0 (snap of the ring positions, ProgressiveOptions::snap): off and on, both methods, on a
  // planar axis-aligned grid and a torus: lossless, byte 6 holds the flag, every prefix decodes to its last
  // complete LOD, byte flips (no CRC) give an error or a valid mesh; an unknown flag bit is kUnsupported.
  std::mt19937_64 rng(99);
  for (const Mesh& m : {gen::grid(18, 18), gen::torus(24, 12)}) {
    for (const ProgressiveMethod method : {ProgressiveMethod::kCollapse, ProgressiveMethod::kRemoval}) {
      for (const int snap : {0, 1}) {
        ProgressiveOptions o;
        o.method = method;
        o.snap = snap;
        o.hausdorff_samples = 0;
        EncodeStats st;
        auto r = progressive_encode(m, o, &st);
        ASSERT_TRUE(r.ok()) << r.error().message;
        const std::string& b = *r;
        ASSERT_GT(b.size(), 8u);
        EXPECT_EQ(static_cast<std::uint8_t>(b[6]), snap);
        EXPECT_EQ(static_cast<std::uint8_t>(b[7]), static_cast<std::uint8_t>(method));  // method byte
        auto dec = decode_mesh(as_bytes(b));
        ASSERT_TRUE(dec.ok()) << dec.error().message;
        auto check = codec::verify_round_trip(m, *dec, st.decoded_to_input, st.bits);
        EXPECT_TRUE(check.ok()) << (check.ok() ? "" : check.error().message);
        auto h = progressive_lods(as_bytes(b));
        ASSERT_TRUE(h.ok());
        EXPECT_EQ(h->snap, snap == 1);
        EXPECT_GE(h->lods.size(), 3u);
        for (std::size_t n = h->lods[0].end_offset; n <= b.size(); n += 1 + b.size() / 60) {
          ProgressiveDecodeInfo info;
          auto d = progressive_decode(as_bytes(b).subspan(0, n), -1, &info);
          ASSERT_TRUE(d.ok()) << n << ": " << d.error().message;
          EXPECT_EQ(d->num_vertices(), h->lods[static_cast<std::size_t>(info.lod)].vertices);
          EXPECT_TRUE(info.lod + 1 == static_cast<int>(h->lods.size()) ||
                      h->lods[static_cast<std::size_t>(info.lod + 1)].end_offset > n);
        }
        for (int i = 0; i < 300; ++i) {
          std::string c = b;
          c[h->header_bytes + rng() % (c.size() - h->header_bytes)] ^= static_cast<char>(1 + rng() % 255);
          auto d = progressive_decode(as_bytes(c), -1, nullptr, false);
          if (d.ok()) {
            EXPECT_TRUE(d->validate().ok());
          }
        }
        std::string u = b;
        u[6] = static_cast<char>(u[6] | 2);
        auto bad = progressive_decode(as_bytes(u), -1, nullptr, false);
        ASSERT_FALSE(bad.ok());
        EXPECT_EQ(bad.error().code, ErrorCode::kUnsupported);
      }
    }
  }
}

TEST(Progressive, HubVerticesRoundTrip) {
  const Mesh m = double_cone(20000);  // 40000 faces, two vertices of degree 20000
  Encoded e = round_trip(m);
  ASSERT_FALSE(e.bytes.empty());
  auto h = progressive_lods(as_bytes(e.bytes));
  ASSERT_TRUE(h.ok()) << h.error().message;
  EXPECT_GE(h->lods.size(), 3u);
  EXPECT_LT(h->lods[0].vertices, m.num_vertices() / 8);
  EXPECT_EQ(h->lods.back().faces, m.num_faces());
}

TEST(Progressive, ActuallyProgressive) {
  const Mesh m = gen::icosphere(4);  // 2562 vertices
  Encoded e = encode(m, 12, 0);
  auto h = progressive_lods(as_bytes(e.bytes));
  ASSERT_TRUE(h.ok()) << h.error().message;
  EXPECT_GE(h->lods.size(), 6u);
  EXPECT_LT(h->lods[0].vertices, m.num_vertices() / 8);
  EXPECT_EQ(h->lods.back().vertices, m.num_vertices());
  EXPECT_EQ(h->lods.back().faces, m.num_faces());
  EXPECT_EQ(h->lods.back().end_offset, e.bytes.size());
  EXPECT_EQ(h->num_vertices, m.num_vertices());
}

// The LOD table: LOD 0's precision and Hausdorff code, then per LOD between first and last the Exp-Golomb codes of
// the code's zigzag fall and of the precision rise, bit-packed (the last LOD implied: code 0, the stream's
// precision); sizes, counts and checksums open the LOD records. The Hausdorff code never stores less than the
// measured value and at most 2.2 % more.
TEST(Progressive, CompactLodTableAndHausdorffCode) {
  const Mesh m = gen::icosphere(4);
  Encoded e = encode(m, 12, 500);
  auto h = progressive_lods(as_bytes(e.bytes));
  ASSERT_TRUE(h.ok()) << h.error().message;
  // The 31 fixed bytes, the varint counts (vertices, faces, LODs) and stream length, LOD 0's precision (1 byte) and
  // Hausdorff code (varint), then exactly the bits of the Exp-Golomb codes (order g chosen by the encoder, the
  // smallest of 0..3) after the 2-bit order, rounded up to a byte.
  auto varint_bytes = [](std::uint64_t v) {
    std::size_t n = 1;
    while (v >= 128) v >>= 7, ++n;
    return n;
  };
  const std::size_t L = h->lods.size();
  ASSERT_LT(L, 128u);
  ASSERT_GE(L, 3u);
  std::vector<std::uint64_t> falls;
  auto code = [&](std::size_t k) { return codec::prog::hausdorff_code(h->lods[k].hausdorff, static_cast<float>(h->diagonal)); };
  for (std::size_t k = 1; k + 1 < L; ++k) falls.push_back(codec::prog::zigzag_fall(code(k - 1), code(k)));
  std::size_t best = SIZE_MAX;
  for (int g = 0; g <= 3; ++g) {
    std::size_t n = 0;
    for (const std::uint64_t f : falls) n += codec::prog::exp_golomb_bits(f, g);
    best = std::min(best, n);
  }
  std::size_t table_bits = 2 + best;
  for (std::size_t k = 1; k + 1 < L; ++k)
    table_bits += codec::prog::exp_golomb_bits(static_cast<std::uint64_t>(h->lods[k].bits - h->lods[k - 1].bits), 0);
  EXPECT_EQ(code(L - 1), 0);
  EXPECT_EQ(h->lods[L - 1].bits, 12);
  EXPECT_EQ(h->known_lods, L);
  EXPECT_EQ(h->stream_bytes, e.bytes.size());
  EXPECT_GT(code(0), 0);
  EXPECT_EQ(h->header_bytes, 31 + varint_bytes(m.num_vertices()) + varint_bytes(m.num_faces()) + varint_bytes(L) +
                                 varint_bytes(e.bytes.size()) + 1 + varint_bytes(code(0)) + (table_bits + 7) / 8);
  // Every cut inside the header is kTruncated, never kCorrupt or a header.
  for (std::size_t n = 31; n < h->header_bytes; ++n) {
    auto t = progressive_lods(as_bytes(e.bytes).subspan(0, n));
    ASSERT_FALSE(t.ok()) << n;
    EXPECT_EQ(t.error().code, ErrorCode::kTruncated) << n;
  }
  // The table bits through the encoder's writer and the decoder give back every code and precision, for tables
  // of 1..40 LODs with random falls, rises and plateaus (codes 0..kHausdorffMaxCode).
  std::mt19937_64 trng(11);
  for (int trial = 0; trial < 200; ++trial) {
    const std::size_t n = 1 + trng() % 40;
    std::vector<std::uint16_t> codes(n);
    std::vector<int> precisions(n);
    int c = static_cast<int>(trng() % codec::prog::kHausdorffMaxCode) + 1, p = 1 + static_cast<int>(trng() % 12);
    for (std::size_t k = 0; k < n; ++k) {
      const int step = trng() % 3 == 0 ? 0 : static_cast<int>(trng() % (trial % 2 ? 400 : 40)) - 5;
      c = std::clamp(c - step, 0, static_cast<int>(codec::prog::kHausdorffMaxCode));
      p = std::min(12, p + (trng() % 4 == 0 ? 1 + static_cast<int>(trng() % 3) : 0));
      codes[k] = static_cast<std::uint16_t>(c);
      precisions[k] = p;
    }
    codes.back() = 0;
    precisions.back() = 12;
    std::string table(1, static_cast<char>(precisions[0]));
    {
      entropy::ByteWriter w(table);
      w.varint(codes[0]);
    }
    codec::prog::append_lod_table_bits(table, codes, precisions);
    // A stream header around it (the decoder parses header + table; no LOD records: none known).
    std::string hdr = e.bytes.substr(0, 31);
    {
      entropy::ByteWriter w(hdr);
      w.varint(100);
      w.varint(196);
      w.varint(n);
      w.varint(100000);
    }
    hdr += table;
    const std::uint16_t crc = codec::prog::header_crc(as_bytes(hdr), hdr.size());
    hdr[29] = static_cast<char>(crc & 0xFF);
    hdr[30] = static_cast<char>(crc >> 8);
    auto back = progressive_lods(as_bytes(hdr));
    ASSERT_TRUE(back.ok()) << trial << ": " << back.error().message;
    ASSERT_EQ(back->header_bytes, hdr.size()) << trial;
    ASSERT_EQ(back->lods.size(), n);
    for (std::size_t k = 0; k < n; ++k) {
      EXPECT_EQ(back->lods[k].bits, precisions[k]) << trial << " " << k;
      EXPECT_EQ(codec::prog::hausdorff_code(back->lods[k].hausdorff, static_cast<float>(back->diagonal)), codes[k])
          << trial << " " << k;
    }
  }
  EXPECT_EQ(h->lods[0].begin_offset, h->header_bytes);
  std::mt19937_64 rng(5);
  for (const float diag : {1.0f, 0.01f, 345.6f}) {
    EXPECT_EQ(codec::prog::hausdorff_code(0.0f, diag), 0);
    EXPECT_EQ(codec::prog::hausdorff_from_code(0, diag), 0.0f);
    for (int i = 0; i < 2000; ++i) {
      const float hd = diag * static_cast<float>(std::exp2(std::uniform_real_distribution<double>(-40, 3)(rng)));
      const std::uint16_t c = codec::prog::hausdorff_code(hd, diag);
      const float back = codec::prog::hausdorff_from_code(c, diag);
      ASSERT_GE(back, hd) << diag << " " << hd;
      ASSERT_LE(back, hd * 1.0222f) << diag << " " << hd;
      if (c > 1) {
        ASSERT_LT(codec::prog::hausdorff_from_code(static_cast<std::uint16_t>(c - 1), diag), hd);
      }
    }
  }
}

// Without the header CRC, every single-bit flip inside the bit-packed LOD table reaches the table parser: it gives
// kCorrupt or kTruncated, or a table that is still well formed (precisions rising within 1..bits to bits at the last
// LOD, the last distance 0); a nonzero padding bit is kCorrupt.
TEST(Progressive, LodTableBitFlipsAreRejectedOrWellFormed) {
  const Mesh m = gen::torus(30, 12);
  Encoded e = encode(m, 12, 500);
  auto h = progressive_lods(as_bytes(e.bytes));
  ASSERT_TRUE(h.ok()) << h.error().message;
  ASSERT_GE(h->lods.size(), 3u);
  std::size_t table_at = 31;
  {
    std::size_t pos = 31;
    for (int field = 0; field < 4; ++field)
      while (static_cast<std::uint8_t>(e.bytes[pos++]) & 0x80) {
      }
    table_at = pos + 1;  // LOD 0's precision byte, then its varint code
    while (static_cast<std::uint8_t>(e.bytes[table_at++]) & 0x80) {
    }
  }
  ASSERT_LT(table_at, h->header_bytes);
  int rejected = 0, accepted = 0;
  for (std::size_t byte = table_at; byte < h->header_bytes; ++byte)
    for (int b = 0; b < 8; ++b) {
      std::string c = e.bytes;
      c[byte] = static_cast<char>(static_cast<std::uint8_t>(c[byte]) ^ (1u << b));
      auto t = progressive_lods(as_bytes(c), /*verify_checksum=*/false);
      if (!t.ok()) {
        EXPECT_TRUE(t.error().code == ErrorCode::kCorrupt || t.error().code == ErrorCode::kTruncated)
            << byte << " " << b << ": " << t.error().message;
        ++rejected;
        continue;
      }
      ++accepted;
      const auto& l = t->lods;
      ASSERT_EQ(l.size(), h->lods.size());
      EXPECT_EQ(l.back().bits, 12);
      EXPECT_EQ(l.back().hausdorff, 0.0f);
      for (std::size_t k = 0; k < l.size(); ++k) {
        EXPECT_GE(l[k].bits, 1);
        EXPECT_LE(l[k].bits, 12);
        if (k > 0) {
          EXPECT_GE(l[k].bits, l[k - 1].bits);
        }
        EXPECT_TRUE(std::isfinite(l[k].hausdorff));
      }
      // With the checksum the same flip is always caught.
      EXPECT_FALSE(progressive_lods(as_bytes(c)).ok()) << byte << " " << b;
    }
  EXPECT_GT(rejected, 0);
  EXPECT_GT(rejected + accepted, 0);
  // The padding: the table's bits (2-bit order, then per inner LOD the falls at the best order and the rises at
  // order 0), the rest of the last header byte must be zero.
  const std::size_t L = h->lods.size();
  auto code = [&](std::size_t k) { return codec::prog::hausdorff_code(h->lods[k].hausdorff, static_cast<float>(h->diagonal)); };
  std::size_t best = SIZE_MAX;
  for (int g = 0; g <= 3; ++g) {
    std::size_t n = 0;
    for (std::size_t k = 1; k + 1 < L; ++k) n += codec::prog::exp_golomb_bits(codec::prog::zigzag_fall(code(k - 1), code(k)), g);
    best = std::min(best, n);
  }
  std::size_t bits = 2 + best;
  for (std::size_t k = 1; k + 1 < L; ++k)
    bits += codec::prog::exp_golomb_bits(static_cast<std::uint64_t>(h->lods[k].bits - h->lods[k - 1].bits), 0);
  ASSERT_EQ(table_at + (bits + 7) / 8, h->header_bytes);
  for (std::size_t b = bits % 8 == 0 ? 8 : bits % 8; b < 8; ++b) {
    std::string c = e.bytes;
    c[h->header_bytes - 1] = static_cast<char>(static_cast<std::uint8_t>(c[h->header_bytes - 1]) ^ (0x80u >> b));
    auto t = progressive_lods(as_bytes(c), false);
    ASSERT_FALSE(t.ok()) << b;
    EXPECT_EQ(t.error().code, ErrorCode::kCorrupt) << b;
  }
}

TEST(Progressive, EveryLodIsValidWithTableCountsAndTopology) {
  for (const Mesh& m : {gen::icosphere(3), gen::torus(30, 12), gen::genus_surface(2, 3), awkward()}) {
    Encoded e = encode(m);
    auto h = progressive_lods(as_bytes(e.bytes));
    ASSERT_TRUE(h.ok()) << h.error().message;
    const auto& lods = h->lods;
    const long long euler_full = static_cast<long long>(m.num_vertices()) - static_cast<long long>(m.num_faces()) / 2;
    for (std::size_t k = 0; k < lods.size(); ++k) {
      SCOPED_TRACE(k);
      ProgressiveDecodeInfo info;
      auto d = progressive_decode(as_bytes(e.bytes), static_cast<int>(k), &info);
      ASSERT_TRUE(d.ok()) << d.error().message;
      EXPECT_TRUE(d->validate().ok());
      EXPECT_EQ(d->num_vertices(), lods[k].vertices);
      EXPECT_EQ(d->num_faces(), lods[k].faces);
      EXPECT_EQ(info.lod, static_cast<int>(k));
      EXPECT_FALSE(info.truncated);
      // Splits add one vertex and two faces: V - F/2 (the Euler characteristic of a closed mesh) never changes.
      EXPECT_EQ(static_cast<long long>(d->num_vertices()) - static_cast<long long>(d->num_faces()) / 2, euler_full);
      if (k > 0) {
        EXPECT_GT(lods[k].vertices, lods[k - 1].vertices);
        EXPECT_EQ(lods[k].begin_offset, lods[k - 1].end_offset);
      }
      // The prefix that ends at this LOD decodes to the same mesh.
      ProgressiveDecodeInfo pinfo;
      auto p = progressive_decode(as_bytes(e.bytes).subspan(0, lods[k].end_offset), -1, &pinfo);
      ASSERT_TRUE(p.ok()) << p.error().message;
      EXPECT_TRUE(*p == *d);
      EXPECT_EQ(pinfo.lod, static_cast<int>(k));
      EXPECT_EQ(pinfo.truncated, k + 1 < lods.size());
    }
    // Distances: the full LOD is exact, the base is the farthest, and coarse-to-fine the values fall overall.
    EXPECT_EQ(lods.back().hausdorff, 0.0f);
    if (lods.size() > 2) {
      EXPECT_GT(lods[0].hausdorff, 0.0f);
      EXPECT_GE(lods[0].hausdorff, lods[lods.size() - 2].hausdorff);
      for (std::size_t k = 1; k < lods.size(); ++k) EXPECT_LE(lods[k].hausdorff, 1.5f * lods[0].hausdorff);
    }
  }
}

TEST(Progressive, StreamingByteByByteGivesTheSameMeshes) {
  const Mesh m = sanitizer() ? gen::icosphere(3) : gen::torus(40, 16);
  Encoded e = encode(m);
  auto h = progressive_lods(as_bytes(e.bytes));
  ASSERT_TRUE(h.ok());
  ProgressiveDecoder dec;
  int seen = 0;
  const auto bytes = as_bytes(e.bytes);
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    ASSERT_TRUE(dec.feed(bytes.subspan(i, 1)).ok());
    EXPECT_EQ(dec.has_header(), i + 1 >= h->header_bytes);
    if (dec.complete_lods() != seen) {
      ASSERT_EQ(dec.complete_lods(), seen + 1) << "one LOD per boundary";
      EXPECT_EQ(i + 1, h->lods[static_cast<std::size_t>(seen)].end_offset);
      auto ref = progressive_decode(bytes, seen);
      ASSERT_TRUE(ref.ok());
      EXPECT_TRUE(dec.mesh() == *ref);
      ++seen;
    }
  }
  EXPECT_TRUE(dec.done());
  EXPECT_EQ(seen, static_cast<int>(h->lods.size()));
  // Bytes after the end are an error, and errors are sticky.
  const std::uint8_t extra = 0;
  EXPECT_FALSE(dec.feed({&extra, 1}).ok());
  EXPECT_FALSE(dec.feed({}).ok());
}

TEST(ProgressiveSafety, EveryPrefixDecodesToALodOrFailsCleanly) {
  Mesh m = awkward();
  Encoded e = encode(m);
  auto h = progressive_lods(as_bytes(e.bytes));
  ASSERT_TRUE(h.ok());
  EXPECT_LT(h->lods[0].bits, h->bits) << "the prefixes must include coarse LODs and refinement records";
  const auto bytes = as_bytes(e.bytes);
  for (std::size_t n = 0; n <= bytes.size(); ++n) {
    for (bool verify : {true, false}) {
      ProgressiveDecodeInfo info;
      auto d = progressive_decode(bytes.subspan(0, n), -1, &info, verify);
      if (n < h->lods[0].end_offset) {
        ASSERT_FALSE(d.ok()) << n;
        EXPECT_TRUE(d.error().code == ErrorCode::kTruncated || d.error().code == ErrorCode::kParse) << n;
        continue;
      }
      ASSERT_TRUE(d.ok()) << n << ": " << d.error().message;
      int want = 0;
      while (want + 1 < static_cast<int>(h->lods.size()) && h->lods[static_cast<std::size_t>(want + 1)].end_offset <= n)
        ++want;
      EXPECT_EQ(info.lod, want);
      EXPECT_EQ(d->num_vertices(), h->lods[static_cast<std::size_t>(want)].vertices);
      DecodeOptions o;
      o.verify_checksum = verify;
      EXPECT_EQ(decode_mesh(bytes.subspan(0, n), o).ok(), n == bytes.size()) << n;
    }
  }
}

// LODs of at most 256 bytes carry a CRC-16 (CCITT), larger ones a CRC-32: either detects every burst of at most
// 16 bits, so every value of every single byte anywhere in the stream is rejected.
TEST(ProgressiveSafety, EverySingleByteChangeIsRejected) {
  const std::string check = "123456789";
  EXPECT_EQ(entropy::crc16_ccitt(check.data(), check.size()), 0x29B1);
  EXPECT_EQ(codec::prog::lod_crc_bytes(256), 2u);
  EXPECT_EQ(codec::prog::lod_crc_bytes(257), 4u);
  for (std::uint64_t p = 250; p < 260; ++p)
    EXPECT_EQ(codec::prog::lod_crc_bytes(p + codec::prog::lod_crc_bytes_for_payload(p)),
              codec::prog::lod_crc_bytes_for_payload(p)) << p;
  const Mesh m = gen::icosphere(3);
  Encoded e = encode(m, 12, 200);
  auto h = progressive_lods(as_bytes(e.bytes));
  ASSERT_TRUE(h.ok()) << h.error().message;
  int small = 0;
  for (const LodInfo& l : h->lods) small += l.end_offset - l.begin_offset <= codec::prog::kSmallLod;
  EXPECT_GE(small, 2);
  const std::uint8_t masks[] = {0x01, 0x80, 0xFF, 0x5A};
  for (std::size_t i = 0; i < e.bytes.size(); ++i) {
    std::string b = e.bytes;
    b[i] = static_cast<char>(static_cast<std::uint8_t>(b[i]) ^ masks[i % 4]);
    EXPECT_FALSE(progressive_decode(as_bytes(b)).ok()) << "byte " << i;
  }
}

TEST(ProgressiveSafety, RandomByteFlipsGiveErrorOrValidMesh) {
  const Mesh m = awkward();
  Encoded e = encode(m);
  std::mt19937_64 rng(777);
  const int trials = sanitizer() ? 1500 : 4000;
  int checksum_rejects = 0, decoded = 0;
  for (int i = 0; i < trials; ++i) {
    std::string b = e.bytes;
    const int flips = 1 + static_cast<int>(rng() % 4);
    for (int k = 0; k < flips; ++k) b[rng() % b.size()] ^= static_cast<char>(1 + rng() % 255);
    const bool verify = i % 4 == 0;
    ProgressiveDecodeInfo info;
    auto d = progressive_decode(as_bytes(b), -1, &info, verify);
    if (d.ok()) {
      ++decoded;
      EXPECT_TRUE(d->validate().ok());
      EXPECT_FALSE(verify) << "the CRCs must catch every flip";
    } else if (verify) {
      ++checksum_rejects;
    }
    // The streaming decoder in chunks agrees with the one-shot decoder about success.
    ProgressiveDecoder s(verify);
    Status st;
    for (std::size_t p = 0; p < b.size() && st.ok(); p += 97)
      st = s.feed(as_bytes(b).subspan(p, std::min<std::size_t>(97, b.size() - p)));
    if (st.ok() && d.ok() && info.lod + 1 == s.complete_lods()) {
      EXPECT_TRUE(s.mesh() == *d);
    }
  }
  EXPECT_EQ(checksum_rejects, (trials + 3) / 4);
  EXPECT_GT(decoded, 0);
}

TEST(Progressive, DevCorpusRoundTrip) {
  const std::filesystem::path dir = TESSERA_DATA_DIR;
  if (!std::filesystem::exists(dir / "bunny00.off")) GTEST_SKIP() << "no dev corpus at " << dir;
  int sanitizer_meshes = 0;
  for (const char* name : {"bunny00", "fandisk", "mannequin-devil", "elephant-with-holes", "bones", "cheese", "knot1",
                           "horizons", "mushroom", "cow", "camel"}) {
    auto m = read_mesh((dir / (std::string(name) + ".off")).string());
    ASSERT_TRUE(m.ok()) << name << ": " << m.error().message;
    // Under sanitizers: three of the meshes up to 10k faces.
    if (sanitizer() && (m->num_faces() > 10000 || ++sanitizer_meshes > 3)) continue;
    SCOPED_TRACE(name);
    Encoded e = round_trip(*m);
    auto single = encode_mesh(*m);
    ASSERT_TRUE(single.ok());
    auto h = progressive_lods(as_bytes(e.bytes));
    ASSERT_TRUE(h.ok());
    EXPECT_GE(h->lods.size(), 3u);
    std::printf("%-20s V=%7llu  progressive %8zu B  single-rate %8zu B  ratio %.3f  conn %.2f bpv  geom %.2f bpv  "
                "lods %zu  base V=%u\n",
                name, static_cast<unsigned long long>(m->num_vertices()), e.bytes.size(), single->size(),
                static_cast<double>(e.bytes.size()) / static_cast<double>(single->size()),
                static_cast<double>(e.stats.connectivity_bits) / static_cast<double>(m->num_vertices()),
                static_cast<double>(e.stats.geometry_bits) / static_cast<double>(m->num_vertices()), h->lods.size(),
                h->lods[0].vertices);
  }
}

// ProgressiveOptions::base_share and budget_shares (docs/progressive.md "Rate-distortion cells"): the base mesh
// is coded single-rate up to 1 % of the stream (finer than the simplification's own base), a LOD ends near 5 %,
// the stream stays lossless and every LOD's prefix decodes to it.
TEST(Progressive, BaseShareAndBudgetLods) {
  const std::filesystem::path dir = TESSERA_DATA_DIR;
  if (!std::filesystem::exists(dir / "mannequin-devil.off")) GTEST_SKIP() << "no dev corpus at " << dir;
  // Under sanitizers the same paths run in the smaller tests (encode() measures, so base_share and the budgets
  // are on there too).
  if (sanitizer()) GTEST_SKIP() << "26k faces, two encodes";
  auto m = read_mesh((dir / "mannequin-devil.off").string());
  ASSERT_TRUE(m.ok()) << m.error().message;
  auto encode_with = [&](bool shares, EncodeStats* st) {
    ProgressiveOptions o;
    o.hausdorff_samples = 1000;
    if (!shares) {
      o.base_share = 0;
      o.budget_shares = {0, 0, 0};
    }
    auto r = progressive_encode(*m, o, st);
    EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
    return r.ok() ? *r : std::string();
  };
  EncodeStats st, st_plain;
  const std::string b = encode_with(true, &st), plain = encode_with(false, &st_plain);
  ASSERT_FALSE(b.empty());
  ASSERT_FALSE(plain.empty());
  auto dec = decode_mesh(as_bytes(b));
  ASSERT_TRUE(dec.ok()) << dec.error().message;
  auto check = codec::verify_round_trip(*m, *dec, st.decoded_to_input, st.bits);
  EXPECT_TRUE(check.ok()) << (check.ok() ? "" : check.error().message);
  auto h = progressive_lods(as_bytes(b));
  auto hp = progressive_lods(as_bytes(plain));
  ASSERT_TRUE(h.ok());
  ASSERT_TRUE(hp.ok());
  // The base fills its share, and holds more than the simplification's own base.
  EXPECT_LE(static_cast<double>(h->lods[0].end_offset), 0.01 * static_cast<double>(b.size()));
  EXPECT_GT(h->lods[0].vertices, hp->lods[0].vertices);
  // Within 1 % and 5 % of each stream, the one with the shares holds at least as many vertices.
  auto finest_within = [](const ProgressiveHeader& hh, double bytes) {
    std::uint32_t v = 0;
    for (const LodInfo& l : hh.lods)
      if (static_cast<double>(l.end_offset) <= bytes) v = l.vertices;
    return v;
  };
  for (const double share : {0.01, 0.05}) {
    SCOPED_TRACE(share);
    EXPECT_GE(finest_within(*h, share * static_cast<double>(b.size())),
              finest_within(*hp, share * static_cast<double>(plain.size())));
  }
  // Every LOD's prefix decodes to that LOD (the budget cut a batch in two: both halves are LODs).
  for (std::size_t k = 0; k < h->lods.size(); ++k) {
    ProgressiveDecodeInfo info;
    auto d = progressive_decode(as_bytes(b).subspan(0, h->lods[k].end_offset), -1, &info);
    ASSERT_TRUE(d.ok()) << k << ": " << d.error().message;
    EXPECT_EQ(info.lod, static_cast<int>(k));
    EXPECT_EQ(d->num_vertices(), h->lods[k].vertices);
    EXPECT_EQ(d->num_faces(), h->lods[k].faces);
  }
}

// The simplifier's distance bound (ProgressiveStats::lod_bounds, the per-face bounds carried through the
// collapses that ProgressiveOptions::bound_quantile vetoes by) is never below the distance it bounds: at full
// precision every LOD's certified lower bound and sampled value of the symmetric Hausdorff distance to the full
// mesh are at most the LOD's bound; the bounds only fall from LOD to LOD and end at 0. With and without the veto.
TEST(Progressive, DistanceBoundIsNeverBelowTheMeasuredDistance) {
  Mesh bumpy = gen::icosphere(4);
  for (Vec3f& p : bumpy.mutable_positions()) {
    const float r = 1.0f + 0.15f * std::sin(5.0f * p.x) * std::cos(4.0f * p.y) + 0.05f * std::sin(9.0f * p.z);
    p = p * r;
  }
  double worst_ratio = 0, best_ratio = 1;
  for (const double veto : {0.0, 0.75})
    for (const Mesh& m : {bumpy, gen::torus(40, 16), gen::genus_surface(3, 3)}) {
      if (sanitizer() && m.num_vertices() > 1500) continue;  // the measures dominate
      SCOPED_TRACE(veto);
      ProgressiveOptions o;
      o.bound_quantile = veto;
      o.coarse_step_fraction = 0;  // every LOD on the full grid: the bound is of the decoded LODs
      o.hausdorff_samples = 0;
      o.base_share = 0;
      o.budget_shares = {0, 0, 0};
      ProgressiveStats ps;
      auto r = progressive_encode(m, o, nullptr, &ps);
      ASSERT_TRUE(r.ok()) << r.error().message;
      auto h = progressive_lods(as_bytes(*r));
      ASSERT_TRUE(h.ok()) << h.error().message;
      ASSERT_EQ(ps.lod_bounds.size(), h->lods.size());
      ASSERT_GE(h->lods.size(), 3u);
      EXPECT_EQ(ps.lod_bounds.back(), 0.0);
      auto full = progressive_decode(as_bytes(*r));
      ASSERT_TRUE(full.ok()) << full.error().message;
      const double step = static_cast<double>(h->side) / 4095.0;
      for (std::size_t k = 0; k + 1 < h->lods.size(); ++k) {
        SCOPED_TRACE(k);
        if (k > 0) {
          EXPECT_LE(ps.lod_bounds[k], ps.lod_bounds[k - 1]);
        }
        auto lod = progressive_decode(as_bytes(*r), static_cast<int>(k));
        ASSERT_TRUE(lod.ok()) << lod.error().message;
        metric::MeasureOptions mo;
        mo.samples = 5 * std::max(full->num_faces(), lod->num_faces());
        mo.tolerance = 1e-3;
        mo.threads = 1;
        auto d = metric::measure_distance(*full, *lod, mo);
        ASSERT_TRUE(d.ok()) << d.error().message;
        EXPECT_GT(d->hausdorff, 0.0);
        const double slack = 1e-6 * ps.lod_bounds[k] + 1e-3 * step;  // float positions
        EXPECT_LE(d->hausdorff, ps.lod_bounds[k] + slack);
        EXPECT_LE(d->hausdorff_lower, ps.lod_bounds[k] + slack);
        worst_ratio = std::max(worst_ratio, d->hausdorff / ps.lod_bounds[k]);
        best_ratio = std::min(best_ratio, d->hausdorff / ps.lod_bounds[k]);
      }
    }
  std::printf("measured / bound: %.3f .. %.3f\n", best_ratio, worst_ratio);
}

TEST(ProgressiveCli, EncodeListDecode) {
  const std::string tmp = (std::filesystem::temp_directory_path() / ("tessera_prog_" + std::to_string(::getpid()))).string();
  ASSERT_TRUE(write_mesh(tmp + ".off", gen::torus(24, 10)).ok());
  auto r = tessera::testing::run_tessera("encode --progressive '" + tmp + ".off' -o '" + tmp + ".tess' --json", tmp);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(tessera::testing::json_field(r.out, "lods"), "");
  r = tessera::testing::run_tessera("lods '" + tmp + ".tess' --json", tmp);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("\"hausdorff\""), std::string::npos);
  r = tessera::testing::run_tessera("decode '" + tmp + ".tess' -o '" + tmp + "_0.off' --lod 0 --json", tmp);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto lod0 = read_mesh(tmp + "_0.off");
  ASSERT_TRUE(lod0.ok());
  const std::string bytes = tessera::testing::slurp(tmp + ".tess");
  auto h = progressive_lods(as_bytes(bytes));
  ASSERT_TRUE(h.ok());
  EXPECT_EQ(lod0->num_vertices(), h->lods[0].vertices);
  // A truncated copy decodes to its last complete LOD with a warning.
  {
    std::FILE* f = std::fopen((tmp + "_cut.tess").c_str(), "wb");
    ASSERT_NE(f, nullptr);
    std::fwrite(bytes.data(), 1, static_cast<std::size_t>(h->lods[1].end_offset + 3), f);
    std::fclose(f);
  }
  r = tessera::testing::run_tessera("decode '" + tmp + "_cut.tess' -o '" + tmp + "_cut.off'", tmp);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("warning"), std::string::npos) << r.err;
  auto cut = read_mesh(tmp + "_cut.off");
  ASSERT_TRUE(cut.ok());
  EXPECT_EQ(cut->num_vertices(), h->lods[1].vertices);
  // --bytes B: the largest LOD within B bytes.
  r = tessera::testing::run_tessera("decode '" + tmp + ".tess' -o '" + tmp + "_b.off' --bytes " +
                               std::to_string(h->lods[2].end_offset + 1),
                           tmp);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto byb = read_mesh(tmp + "_b.off");
  ASSERT_TRUE(byb.ok());
  EXPECT_EQ(byb->num_vertices(), h->lods[2].vertices);
  // --max-error 0: the full mesh.
  r = tessera::testing::run_tessera("decode '" + tmp + ".tess' -o '" + tmp + "_e.off' --max-error 0", tmp);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto full = read_mesh(tmp + "_e.off");
  ASSERT_TRUE(full.ok());
  EXPECT_EQ(full->num_vertices(), h->num_vertices);
  // A corrupted file is a clean error.
  std::string bad = bytes;
  bad[bad.size() / 2] ^= 0x55;
  {
    std::FILE* f = std::fopen((tmp + "_bad.tess").c_str(), "wb");
    ASSERT_NE(f, nullptr);
    std::fwrite(bad.data(), 1, bad.size(), f);
    std::fclose(f);
  }
  r = tessera::testing::run_tessera("decode '" + tmp + "_bad.tess' -o '" + tmp + "_bad.off'", tmp);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("tessera: "), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(tmp + "_bad.off"));
  for (const char* s : {".off", ".tess", "_0.off", "_cut.tess", "_cut.off", "_b.off", "_e.off", "_bad.tess"})
    std::remove((tmp + s).c_str());
}

// --- the vertex-removal method (codec/progressive/removal.h) ---

namespace {
constexpr ProgressiveMethod kRemoval = ProgressiveMethod::kRemoval;

double extra(const EncodeStats& s, const char* key) {
  for (const auto& [k, v] : s.extra)
    if (k == key) return v;
  return -1;
}
}  // namespace

TEST(ProgressiveRemoval, GeneratedMeshesRoundTrip) {
  for (const Mesh& m : {gen::icosphere(4), gen::torus(40, 16), gen::genus_surface(3, 3), gen::grid(20, 13),
                        gen::two_parts_one_vertex(), gen::fin(), gen::triangle_soup(64, 9), awkward()}) {
    Encoded e = round_trip(m, 12, 0, kRemoval);
    ASSERT_FALSE(e.bytes.empty());
    EXPECT_EQ(static_cast<std::uint8_t>(e.bytes[7]), 1u) << "method byte";
    auto h = progressive_lods(as_bytes(e.bytes));
    ASSERT_TRUE(h.ok()) << h.error().message;
    EXPECT_EQ(h->method, kRemoval);
  }
  round_trip(gen::icosphere(3), 4, 0, kRemoval);
  round_trip(gen::icosphere(3), 24, 0, kRemoval);
  Mesh empty;
  round_trip(empty, 12, 0, kRemoval);
}

TEST(ProgressiveRemoval, ActuallyProgressive) {
  const Mesh m = gen::icosphere(4);  // 2562 vertices, all of degree 5 or 6
  Encoded e = encode(m, 12, 0, kRemoval);
  auto h = progressive_lods(as_bytes(e.bytes));
  ASSERT_TRUE(h.ok()) << h.error().message;
  EXPECT_GE(h->lods.size(), 6u);
  EXPECT_LT(h->lods[0].vertices, m.num_vertices() / 4);
  EXPECT_EQ(h->lods.back().vertices, m.num_vertices());
  EXPECT_EQ(h->lods.back().faces, m.num_faces());
  EXPECT_EQ(h->lods.back().end_offset, e.bytes.size());
  EXPECT_LE(extra(e.stats, "max_removed_degree"), 8.0);
  EXPECT_EQ(extra(e.stats, "removed_vertices"), static_cast<double>(m.num_vertices() - h->lods[0].vertices));
}

TEST(ProgressiveRemoval, EveryLodIsValidWithTableCountsAndTopology) {
  for (const Mesh& m : {gen::icosphere(3), gen::torus(30, 12), gen::genus_surface(2, 3), awkward()}) {
    Encoded e = encode(m, 12, 500, kRemoval);
    auto h = progressive_lods(as_bytes(e.bytes));
    ASSERT_TRUE(h.ok()) << h.error().message;
    const auto& lods = h->lods;
    EXPECT_GE(lods.size(), 3u);
    const long long euler_full = static_cast<long long>(m.num_vertices()) - static_cast<long long>(m.num_faces()) / 2;
    for (std::size_t k = 0; k < lods.size(); ++k) {
      SCOPED_TRACE(k);
      ProgressiveDecodeInfo info;
      auto d = progressive_decode(as_bytes(e.bytes), static_cast<int>(k), &info);
      ASSERT_TRUE(d.ok()) << d.error().message;
      EXPECT_TRUE(d->validate().ok());
      EXPECT_EQ(d->num_vertices(), lods[k].vertices);
      EXPECT_EQ(d->num_faces(), lods[k].faces);
      EXPECT_EQ(info.lod, static_cast<int>(k));
      // A removal of a degree-d vertex takes d faces and gives back d - 2: V - F/2 never changes.
      EXPECT_EQ(static_cast<long long>(d->num_vertices()) - static_cast<long long>(d->num_faces()) / 2, euler_full);
      ProgressiveDecodeInfo pinfo;
      auto p = progressive_decode(as_bytes(e.bytes).subspan(0, lods[k].end_offset), -1, &pinfo);
      ASSERT_TRUE(p.ok()) << p.error().message;
      EXPECT_TRUE(*p == *d);
      EXPECT_EQ(pinfo.truncated, k + 1 < lods.size());
    }
    EXPECT_EQ(lods.back().hausdorff, 0.0f);
    if (lods.size() > 2) {
      EXPECT_GT(lods[0].hausdorff, 0.0f);
      EXPECT_GE(lods[0].hausdorff, lods[lods.size() - 2].hausdorff);
    }
  }
}

TEST(ProgressiveRemoval, StreamingByteByByteGivesTheSameMeshes) {
  const Mesh m = sanitizer() ? gen::icosphere(3) : gen::torus(40, 16);
  Encoded e = encode(m, 12, 0, kRemoval);
  auto h = progressive_lods(as_bytes(e.bytes));
  ASSERT_TRUE(h.ok());
  ProgressiveDecoder dec;
  int seen = 0;
  const auto bytes = as_bytes(e.bytes);
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    ASSERT_TRUE(dec.feed(bytes.subspan(i, 1)).ok());
    if (dec.complete_lods() != seen) {
      ASSERT_EQ(dec.complete_lods(), seen + 1);
      EXPECT_EQ(i + 1, h->lods[static_cast<std::size_t>(seen)].end_offset);
      auto ref = progressive_decode(bytes, seen);
      ASSERT_TRUE(ref.ok());
      EXPECT_TRUE(dec.mesh() == *ref);
      ++seen;
    }
  }
  EXPECT_TRUE(dec.done());
  EXPECT_EQ(seen, static_cast<int>(h->lods.size()));
}

TEST(ProgressiveRemovalSafety, EveryPrefixDecodesToALodOrFailsCleanly) {
  const Mesh m = awkward();
  Encoded e = encode(m, 12, 500, kRemoval);
  auto h = progressive_lods(as_bytes(e.bytes));
  ASSERT_TRUE(h.ok());
  ASSERT_GE(h->lods.size(), 2u);
  EXPECT_LT(h->lods[0].bits, h->bits) << "the prefixes must include coarse LODs and refinement records";
  const auto bytes = as_bytes(e.bytes);
  for (std::size_t n = 0; n <= bytes.size(); ++n) {
    for (bool verify : {true, false}) {
      ProgressiveDecodeInfo info;
      auto d = progressive_decode(bytes.subspan(0, n), -1, &info, verify);
      if (n < h->lods[0].end_offset) {
        ASSERT_FALSE(d.ok()) << n;
        EXPECT_TRUE(d.error().code == ErrorCode::kTruncated || d.error().code == ErrorCode::kParse) << n;
        continue;
      }
      ASSERT_TRUE(d.ok()) << n << ": " << d.error().message;
      int want = 0;
      while (want + 1 < static_cast<int>(h->lods.size()) && h->lods[static_cast<std::size_t>(want + 1)].end_offset <= n)
        ++want;
      EXPECT_EQ(info.lod, want);
      EXPECT_EQ(d->num_vertices(), h->lods[static_cast<std::size_t>(want)].vertices);
    }
  }
}

TEST(ProgressiveRemovalSafety, RandomByteFlipsGiveErrorOrValidMesh) {
  const Mesh m = awkward();
  Encoded e = encode(m, 12, 500, kRemoval);
  std::mt19937_64 rng(4242);
  const int trials = sanitizer() ? 1500 : 4000;
  int checksum_rejects = 0, decoded = 0, batch_errors = 0;
  for (int i = 0; i < trials; ++i) {
    std::string b = e.bytes;
    const int flips = 1 + static_cast<int>(rng() % 4);
    // Half of the trials flip only batch bytes (past the base mesh), to reach the removal decoder.
    auto h = progressive_lods(as_bytes(e.bytes));
    ASSERT_TRUE(h.ok());
    const std::size_t lo = i % 2 ? h->lods[0].end_offset : 0;
    for (int k = 0; k < flips; ++k) b[lo + rng() % (b.size() - lo)] ^= static_cast<char>(1 + rng() % 255);
    const bool verify = i % 4 == 0;
    ProgressiveDecodeInfo info;
    auto d = progressive_decode(as_bytes(b), -1, &info, verify);
    if (d.ok()) {
      ++decoded;
      EXPECT_TRUE(d->validate().ok());
      EXPECT_FALSE(verify) << "the CRCs must catch every flip";
    } else {
      if (verify) ++checksum_rejects;
      EXPECT_NE(d.error().code, ErrorCode::kInternal) << d.error().message;
      if (!verify && d.error().message.find("batch") != std::string::npos) ++batch_errors;
    }
    ProgressiveDecoder s(verify);
    Status st;
    for (std::size_t p = 0; p < b.size() && st.ok(); p += 97)
      st = s.feed(as_bytes(b).subspan(p, std::min<std::size_t>(97, b.size() - p)));
    if (st.ok() && d.ok() && info.lod + 1 == s.complete_lods()) {
      EXPECT_TRUE(s.mesh() == *d);
    }
  }
  EXPECT_EQ(checksum_rejects, (trials + 3) / 4);
  EXPECT_GT(decoded, 0);
  EXPECT_GT(batch_errors, 0) << "the removal decoder's own checks were never reached";
}

// Removal vs collapse vs the seed's formula vs the single-rate file, per corpus mesh (figures in
// docs/progressive.md).
TEST(ProgressiveRemoval, DevCorpusRoundTrip) {
  const std::filesystem::path dir = TESSERA_DATA_DIR;
  if (!std::filesystem::exists(dir / "bunny00.off")) GTEST_SKIP() << "no dev corpus at " << dir;
  int sanitizer_meshes = 0;
  for (const char* name : {"bunny00", "fandisk", "mannequin-devil", "elephant-with-holes", "bones", "cheese", "knot1",
                           "horizons", "mushroom", "cow", "camel"}) {
    auto m = read_mesh((dir / (std::string(name) + ".off")).string());
    ASSERT_TRUE(m.ok()) << name << ": " << m.error().message;
    if (sanitizer() && (m->num_faces() > 10000 || ++sanitizer_meshes > 3)) continue;
    SCOPED_TRACE(name);
    Encoded r = round_trip(*m, 12, 0, kRemoval);
    Encoded c = encode(*m, 12, 0);
    auto single = encode_mesh(*m);
    ASSERT_TRUE(single.ok());
    auto h = progressive_lods(as_bytes(r.bytes));
    ASSERT_TRUE(h.ok());
    EXPECT_GE(h->lods.size(), 3u);
    const double nv = static_cast<double>(m->num_vertices());
    const double removed = extra(r.stats, "removed_vertices");
    std::printf("%-20s V=%7.0f  removal %8zu B conn %5.2f bpv (batches %5.2f b/removed: select %.2f swap %.2f; seed "
                "%.1f)  collapse %8zu B conn %5.2f bpv  single-rate %8zu B  lods %zu base V=%u\n",
                name, nv, r.bytes.size(), static_cast<double>(r.stats.connectivity_bits) / nv,
                (extra(r.stats, "select_bits") + extra(r.stats, "swap_bits")) / std::max(1.0, removed),
                extra(r.stats, "select_bits") / std::max(1.0, removed),
                extra(r.stats, "swap_bits") / std::max(1.0, removed),
                extra(r.stats, "seed_formula_bits") / std::max(1.0, removed), c.bytes.size(),
                static_cast<double>(c.stats.connectivity_bits) / nv, single->size(), h->lods.size(),
                h->lods[0].vertices);
  }
}

TEST(ProgressiveRemovalCli, EncodeListDecode) {
  const std::string tmp =
      (std::filesystem::temp_directory_path() / ("tessera_rem_" + std::to_string(::getpid()))).string();
  const Mesh m = gen::torus(24, 10);
  ASSERT_TRUE(write_mesh(tmp + ".off", m).ok());
  auto r = tessera::testing::run_tessera(
      "encode --progressive --method removal '" + tmp + ".off' -o '" + tmp + ".tess' --json", tmp);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(tessera::testing::json_field(r.out, "swap_bits"), "");
  const std::string bytes = tessera::testing::slurp(tmp + ".tess");
  auto h = progressive_lods(as_bytes(bytes));
  ASSERT_TRUE(h.ok());
  ASSERT_GE(h->lods.size(), 3u);
  EXPECT_EQ(h->method, kRemoval);
  r = tessera::testing::run_tessera("lods '" + tmp + ".tess' --json", tmp);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("\"hausdorff\""), std::string::npos);
  EXPECT_EQ(tessera::testing::json_field(r.out, "method"), "\"removal\"");
  r = tessera::testing::run_tessera("decode '" + tmp + ".tess' -o '" + tmp + "_1.off' --lod 1", tmp);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto lod1 = read_mesh(tmp + "_1.off");
  ASSERT_TRUE(lod1.ok());
  EXPECT_EQ(lod1->num_vertices(), h->lods[1].vertices);
  r = tessera::testing::run_tessera("decode '" + tmp + ".tess' -o '" + tmp + "_b.off' --bytes " +
                                        std::to_string(h->lods[2].end_offset + 1),
                                    tmp);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto byb = read_mesh(tmp + "_b.off");
  ASSERT_TRUE(byb.ok());
  EXPECT_EQ(byb->num_vertices(), h->lods[2].vertices);
  r = tessera::testing::run_tessera("decode '" + tmp + ".tess' -o '" + tmp + "_e.off' --max-error 0", tmp);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto full = read_mesh(tmp + "_e.off");
  ASSERT_TRUE(full.ok());
  EXPECT_EQ(full->num_vertices(), m.num_vertices());
  EXPECT_EQ(full->num_faces(), m.num_faces());
  for (const char* s : {".off", ".tess", "_1.off", "_b.off", "_e.off"}) std::remove((tmp + s).c_str());
}
