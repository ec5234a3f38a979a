// Threaded encoding (EncodeOptions::threads): the stream must not depend on the thread count. Every codec, the dev
// corpus at 8, 12 and 16 bits, and generated meshes of sizes around the single-thread cut-off (small meshes keep
// one thread) encode to identical bytes with threads = 1, 2 and the default (0 = hardware concurrency), and the
// threaded stream still round-trips.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "codec_test_util.h"
#include "tessera/codec/codec.h"
#include "tessera/core/generators.h"
#include "tessera/io/mesh_io.h"

using namespace tessera;

namespace {

void expect_same_bytes(const Mesh& m, const EncodeOptions& base) {
  EncodeOptions one = base, two = base, dflt = base;
  one.threads = 1;
  two.threads = 2;
  dflt.threads = 0;
  auto a = encode_mesh(m, one);
  auto b = encode_mesh(m, two);
  auto c = encode_mesh(m, dflt);
  ASSERT_TRUE(a.ok()) << a.error().message;
  ASSERT_TRUE(b.ok()) << b.error().message;
  ASSERT_TRUE(c.ok()) << c.error().message;
  EXPECT_GT(a->size(), 40u);
  EXPECT_EQ(*a, *b) << "threads = 2 changed the stream";
  EXPECT_EQ(*a, *c) << "threads = 0 changed the stream";
  auto d = decode_mesh(tessera::testing::as_bytes(*b));
  ASSERT_TRUE(d.ok()) << d.error().message;
  EXPECT_EQ(d->num_faces(), m.num_faces());
  EXPECT_EQ(d->num_vertices(), m.num_vertices());
}

}  // namespace

TEST(CodecThreads, GeneratedMeshesSameBytes) {
  // Sizes below, around and above the cut-off and the trial prefix (512 vertices).
  for (int n : {4, 10, 12, 16, 24, 40}) {
    SCOPED_TRACE(n);
    const Mesh m = gen::torus(n, 2 * n);
    for (const auto& c : available_codecs()) {
      SCOPED_TRACE(c.name);
      EncodeOptions o;
      o.codec = c.id;
      expect_same_bytes(m, o);
    }
  }
}

TEST(CodecThreads, DevCorpusSameBytes) {
  const std::filesystem::path dir = TESSERA_DATA_DIR;
  if (!std::filesystem::exists(dir / "bunny00.off")) GTEST_SKIP() << "no dev corpus at " << dir;
  for (const char* name : {"elephant-with-holes", "horizons", "cheese", "mushroom", "bunny00"}) {
    auto m = read_mesh((dir / (std::string(name) + ".off")).string());
    ASSERT_TRUE(m.ok()) << name << ": " << m.error().message;
    SCOPED_TRACE(name);
    for (int bits : {8, 12, 16}) {
      SCOPED_TRACE(bits);
      EncodeOptions o;
      o.bits = bits;
      expect_same_bytes(*m, o);
    }
  }
}
