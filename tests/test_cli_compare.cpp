// `tessera compare`: one row per available codec, every codec lossless on generated and corpus meshes, the
// documented JSON keys, sizes that agree with `tessera encode`, and one-line failures.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include <unistd.h>

#include "cli_util.h"
#include "tessera/codec/codec.h"
#include "tessera/core/generators.h"
#include "tessera/io/mesh_io.h"

using namespace tessera;
using tessera::testing::json_field;
using tessera::testing::run_tessera;

namespace {

std::string tmp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("tessera_compare_" + std::to_string(getpid()) + "_" + name))
      .string();
}

// The objects of a JSON array of flat objects, as text.
std::vector<std::string> objects(const std::string& json) {
  std::vector<std::string> out;
  for (std::size_t b = json.find('{'); b != std::string::npos; b = json.find('{', b + 1)) {
    const std::size_t e = json.find('}', b);
    if (e == std::string::npos) break;
    out.push_back(json.substr(b, e - b + 1));
    b = e;
  }
  return out;
}

}  // namespace

TEST(CliCompare, EveryCodecLosslessWithDocumentedKeys) {
  const std::string off = tmp_path("torus.off");
  Mesh m = gen::torus(20, 10);
  m.add_vertex({5, 5, 5});  // an isolated vertex too
  ASSERT_TRUE(write_mesh(off, m).ok());
  const auto r = run_tessera("compare '" + off + "' --bits 11 --repeat 1 --json", tmp_path("run"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto objs = objects(r.out);
  ASSERT_EQ(objs.size(), available_codecs().size());
  for (std::size_t i = 0; i < objs.size(); ++i) {
    const std::string& o = objs[i];
    EXPECT_EQ(json_field(o, "codec"), "\"" + std::string(available_codecs()[i].name) + "\"");
    EXPECT_EQ(json_field(o, "lossless"), "true") << o;
    for (const char* k : {"connectivity_bits_per_vertex", "geometry_bits_per_vertex", "bytes", "encode_seconds",
                          "decode_seconds"})
      EXPECT_FALSE(json_field(o, k).empty()) << k << " missing in " << o;
    EXPECT_GT(std::stod(json_field(o, "bytes")), 0.0);
    EXPECT_GT(std::stod(json_field(o, "connectivity_bits_per_vertex")), 0.0);
    EXPECT_TRUE(json_field(o, "error").empty()) << o;
  }
  // The edgebreaker row's size is the size `tessera encode` writes.
  const std::string tess = tmp_path("torus.tess");
  const auto e = run_tessera("encode '" + off + "' -o '" + tess + "' --bits 11 --json", tmp_path("enc"));
  ASSERT_EQ(e.exit_code, 0) << e.err;
  EXPECT_EQ(json_field(e.out, "bytes"), json_field(objs[0], "bytes"));
  EXPECT_EQ(std::filesystem::file_size(tess), std::stoull(json_field(objs[0], "bytes")));
  std::filesystem::remove(tess);
  std::filesystem::remove(off);
}

TEST(CliCompare, CorpusSubsetTable) {
  const std::string path = std::string(TESSERA_DATA_DIR) + "/fandisk.off";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "dev corpus not extracted";
  const auto r = run_tessera("compare '" + path + "' --codecs gtm,edgebreaker --repeat 1", tmp_path("run"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("6475 vertices, 12946 faces, 12 bits"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\ngtm "), std::string::npos);
  EXPECT_NE(r.out.find("\nedgebreaker "), std::string::npos);
  EXPECT_EQ(r.out.find("\nstrips "), std::string::npos);
  EXPECT_EQ(r.out.find("NO"), std::string::npos);
}

TEST(CliCompare, FailuresAreOneCleanLine) {
  const std::string off = tmp_path("quad.off");
  ASSERT_TRUE(write_mesh(off, gen::cube_quads()).ok());
  for (const std::string& args : {"compare '" + off + "'", "compare '" + off + "' --codecs edgebreaker,nope",
                                  std::string("compare /nonexistent/x.off"), "compare '" + off + "' --bits 0"}) {
    const auto r = run_tessera(args, tmp_path("run"));
    EXPECT_NE(r.exit_code, 0) << args;
    EXPECT_TRUE(r.out.empty()) << args << ": " << r.out;
    EXPECT_FALSE(r.err.empty()) << args;
    if (args.find("--bits 0") == std::string::npos) {
      EXPECT_EQ(r.err.rfind("tessera: ", 0), 0u) << r.err;
      EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << r.err;
    }
  }
  std::filesystem::remove(off);
}
