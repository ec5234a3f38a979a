// `tessera info`: the JSON report against an independent count on real meshes in all four formats, the exact key
// set, and clean failures.
#include <gtest/gtest.h>

#include <filesystem>
#include <set>

#include "cli_util.h"
#include "naive_topology.h"
#include "tessera/core/generators.h"
#include "tessera/io/mesh_io.h"

using namespace tessera;
using namespace tessera::testing;
namespace fs = std::filesystem;

namespace {

fs::path temp_dir() {
  fs::path d = fs::temp_directory_path() / ("tessera_cli_info_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

std::uint64_t num(const std::string& json, const std::string& key) {
  const std::string v = json_field(json, key);
  EXPECT_FALSE(v.empty()) << "missing key " << key;
  return v.empty() ? ~0ull : static_cast<std::uint64_t>(std::stoll(v));
}

void check_against_naive(const fs::path& file, const std::string& label) {
  auto mesh = read_mesh(file.string());
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  const NaiveCount n = naive(*mesh);
  const RunResult r = run_tessera("info --json '" + file.string() + "'", file.string());
  ASSERT_EQ(r.exit_code, 0) << label << ": " << r.err;
  EXPECT_EQ(num(r.out, "faces"), mesh->num_faces()) << label;
  EXPECT_EQ(num(r.out, "edges"), n.edges) << label;
  EXPECT_EQ(num(r.out, "boundary_edges"), n.boundary) << label;
  EXPECT_EQ(num(r.out, "components"), n.components) << label;
  EXPECT_EQ(num(r.out, "nonmanifold_edges"), n.nonmanifold) << label;
  EXPECT_EQ(static_cast<std::int64_t>(num(r.out, "euler")), n.euler) << label;
  EXPECT_NEAR(std::stod(json_field(r.out, "valence_entropy")), n.valence_entropy, 5e-4) << label;
  for (auto [d, c] : n.degrees) EXPECT_EQ(num(r.out, std::to_string(d)), c) << label << " degree " << d;
}

}  // namespace

TEST(CliInfo, JsonHasExactlyTheDocumentedKeys) {
  const fs::path dir = temp_dir();
  const fs::path f = dir / "cube.obj";
  ASSERT_TRUE(write_mesh(f.string(), gen::cube_quads()).ok());
  const RunResult r = run_tessera("info --json '" + f.string() + "'", f.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::set<std::string> top;
  int depth = 0;
  std::string key;
  bool in_str = false;
  std::string cur;
  for (std::size_t i = 0; i < r.out.size(); ++i) {
    const char c = r.out[i];
    if (in_str) {
      if (c == '"') { in_str = false; key = cur; }
      else cur += c;
      continue;
    }
    if (c == '"') { in_str = true; cur.clear(); }
    else if (c == ':' && depth == 1) top.insert(key);
    else if (c == '{' || c == '[') ++depth;
    else if (c == '}' || c == ']') --depth;
  }
  const std::set<std::string> expected = {"vertices", "used_vertices", "faces", "edges", "boundary_edges",
                                          "boundary_loops", "components", "nonmanifold_edges",
                                          "nonmanifold_vertices", "euler", "genus", "orientable",
                                          "degenerate_faces", "duplicate_faces", "face_degrees",
                                          "valence_entropy", "bbox", "storage_bits"};
  EXPECT_EQ(top, expected);
  EXPECT_EQ(num(r.out, "4"), 6u);
  EXPECT_EQ(num(r.out, "genus"), 0u);
  fs::remove_all(dir);
}

TEST(CliInfo, CorpusInAllFormatsMatchesIndependentCount) {
  const fs::path data = TESSERA_DATA_DIR;
  if (!fs::exists(data / "bunny00.off")) GTEST_SKIP() << "dev corpus missing";
  const fs::path dir = temp_dir();
  // Many boundary loops, many components, high genus, a torus, two components with boundary, a disk.
  // (The bunny is covered by test_topology; here each mesh costs four CLI runs and four map-based counts.)
  const std::vector<std::string> names = {"elephant-with-holes", "bones", "cheese", "knot1", "horizons", "mushroom"};
  for (const auto& name : names) {
    auto mesh = read_mesh((data / (name + ".off")).string());
    ASSERT_TRUE(mesh.ok()) << mesh.error().message;
    check_against_naive(data / (name + ".off"), name + ".off");
    for (const char* ext : {".obj", ".ply", ".stl"}) {
      const fs::path f = dir / (name + ext);
      ASSERT_TRUE(write_mesh(f.string(), *mesh).ok());
      check_against_naive(f, name + ext);
    }
  }
  // Non-manifold and polygonal inputs too.
  const Mesh fixtures[] = {gen::fin(), gen::two_parts_one_vertex(), gen::catmull_clark_cube(2),
                           gen::genus_surface(3, 2)};
  int i = 0;
  for (const Mesh& m : fixtures) {
    for (const char* ext : {".obj", ".ply", ".off", ".stl"}) {
      const fs::path f = dir / ("fixture" + std::to_string(i) + ext);
      ASSERT_TRUE(write_mesh(f.string(), m).ok());
      check_against_naive(f, f.filename().string());
    }
    ++i;
  }
  fs::remove_all(dir);
}

TEST(CliInfo, FailuresAreOneCleanLine) {
  const fs::path dir = temp_dir();
  const fs::path missing = dir / "does-not-exist.off";
  RunResult r = run_tessera("info '" + missing.string() + "'", missing.string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_EQ(r.err.rfind("tessera: ", 0), 0u) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find("does-not-exist.off"), std::string::npos);

  const fs::path bad = dir / "bad.off";
  { std::ofstream(bad) << "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n"; }
  r = run_tessera("info '" + bad.string() + "'", bad.string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_EQ(r.err.rfind("tessera: ", 0), 0u) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;

  r = run_tessera("info --help", (dir / "help").string());
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("--json"), std::string::npos);
  r = run_tessera("info", (dir / "noarg").string());
  EXPECT_NE(r.exit_code, 0);
  fs::remove_all(dir);
}
