// Mesh file I/O: bit-exact round trips through every format, the syntax variants of each reader, clean errors
// on bad, truncated and corrupted input (assimp's invalid models, corpus files cut and byte-flipped), atomic
// writes, and the `tessera convert` command.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cstring>
#include <filesystem>
#include <map>
#include <random>
#include <set>

#include <fmt/format.h>

#include "cli_util.h"
#include "tessera/core/generators.h"
#include "tessera/io/mesh_io.h"

using namespace tessera;
namespace fs = std::filesystem;

namespace {

std::span<const std::uint8_t> as_bytes(std::string_view s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

Result<Mesh> parse(std::string_view text, MeshFormat f) { return read_mesh_from_memory(as_bytes(text), f, "t"); }

Mesh parse_ok(std::string_view text, MeshFormat f) {
  auto r = parse(text, f);
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
  if (!r.ok()) return Mesh();
  EXPECT_TRUE(r->validate().ok());
  return std::move(r).value();
}

// Error with the given code whose message starts with "t:" and contains `part`.
void expect_error(std::string_view text, MeshFormat f, ErrorCode code, std::string_view part) {
  auto r = parse(text, f);
  ASSERT_FALSE(r.ok()) << "accepted: " << text.substr(0, 80);
  EXPECT_EQ(r.error().code, code) << r.error().message;
  EXPECT_EQ(r.error().message.rfind("t:", 0), 0u) << r.error().message;
  EXPECT_NE(r.error().message.find(part), std::string::npos) << r.error().message << " (wanted '" << part << "')";
  EXPECT_EQ(r.error().message.find('\n'), std::string::npos) << "multi-line message";
}

bool same_bits(const Vec3f& a, const Vec3f& b) {
  return std::bit_cast<std::uint32_t>(a.x) == std::bit_cast<std::uint32_t>(b.x) &&
         std::bit_cast<std::uint32_t>(a.y) == std::bit_cast<std::uint32_t>(b.y) &&
         std::bit_cast<std::uint32_t>(a.z) == std::bit_cast<std::uint32_t>(b.z);
}

void expect_identical(const Mesh& a, const Mesh& b, const std::string& label) {
  ASSERT_EQ(a.num_vertices(), b.num_vertices()) << label;
  ASSERT_EQ(a.num_faces(), b.num_faces()) << label;
  for (std::size_t i = 0; i < a.num_vertices(); ++i)
    ASSERT_TRUE(same_bits(a.positions()[i], b.positions()[i])) << label << " vertex " << i;
  ASSERT_TRUE(std::equal(a.face_begin().begin(), a.face_begin().end(), b.face_begin().begin())) << label;
  ASSERT_TRUE(std::equal(a.indices().begin(), a.indices().end(), b.indices().begin())) << label;
}

std::vector<std::pair<std::string, Mesh>> sample_meshes() {
  std::vector<std::pair<std::string, Mesh>> v;
  v.emplace_back("icosphere2", gen::icosphere(2));
  v.emplace_back("torus", gen::torus(9, 5));
  v.emplace_back("grid", gen::grid(6, 4, 0.1f));
  v.emplace_back("cube_quads", gen::cube_quads());
  v.emplace_back("catmull_clark1", gen::catmull_clark_cube(1));
  v.emplace_back("soup", gen::triangle_soup(40, 7));
  Mesh poly;  // a pentagon, a quad and a triangle, awkward floats (negative zero, subnormal, large, tiny)
  poly.add_vertex({0.1f, -0.0f, 1e-40f});
  poly.add_vertex({3.4e38f, -1.17549435e-38f, 0.3333333f});
  poly.add_vertex({-7.0f, 1.0f / 3.0f, 123456.789f});
  poly.add_vertex({1e-7f, 2.5f, -0.1f});
  poly.add_vertex({9.999999e9f, 0.5f, 16777217.0f});
  poly.add_vertex({-1.5f, -2.5f, 3.14159265f});
  const VertexId pent[5] = {VertexId(0), VertexId(1), VertexId(2), VertexId(3), VertexId(4)};
  poly.add_face(pent);
  const VertexId quad[4] = {VertexId(5), VertexId(0), VertexId(2), VertexId(4)};
  poly.add_face(quad);
  poly.add_triangle(1, 3, 5);
  v.emplace_back("polygons", std::move(poly));
  v.emplace_back("empty", Mesh());
  return v;
}

Mesh roundtrip(const Mesh& m, MeshFormat f, const WriteOptions& wo = {}) {
  auto bytes = write_mesh_to_memory(m, f, wo);
  EXPECT_TRUE(bytes.ok());
  if (!bytes.ok()) return Mesh();
  return parse_ok(*bytes, f);
}

// STL holds a triangle list: after welding, every fan triangle of the original must come back with bit-identical
// corner positions, and the vertex count must equal the number of distinct referenced positions.
void expect_stl_equivalent(const Mesh& orig, const Mesh& back, const std::string& label) {
  std::set<std::array<std::uint32_t, 3>> distinct;
  std::vector<std::array<Vec3f, 3>> tris;
  for (std::size_t f = 0; f < orig.num_faces(); ++f) {
    const auto fv = orig.face(FaceId(static_cast<std::uint32_t>(f)));
    for (std::size_t k = 1; k + 1 < fv.size(); ++k)
      tris.push_back({orig.position(fv[0]), orig.position(fv[k]), orig.position(fv[k + 1])});
    for (VertexId v : fv) {
      const Vec3f p = orig.position(v);
      distinct.insert({std::bit_cast<std::uint32_t>(p.x), std::bit_cast<std::uint32_t>(p.y),
                       std::bit_cast<std::uint32_t>(p.z)});
    }
  }
  ASSERT_EQ(back.num_faces(), tris.size()) << label;
  ASSERT_TRUE(back.all_triangles()) << label;
  EXPECT_EQ(back.num_vertices(), distinct.size()) << label;
  for (std::size_t t = 0; t < tris.size(); ++t) {
    const auto tv = back.triangle(FaceId(static_cast<std::uint32_t>(t)));
    for (int k = 0; k < 3; ++k) ASSERT_TRUE(same_bits(back.position(tv[k]), tris[t][k])) << label << " tri " << t;
  }
}

std::string corpus(const std::string& name) { return std::string(TESSERA_DATA_DIR) + "/" + name; }
bool have_corpus() { return fs::exists(corpus("bunny00.off")); }

fs::path temp_dir(const std::string& tag) {
  fs::path d = fs::temp_directory_path() / ("tessera_test_io_" + tag + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// Little / big endian byte builders for hand-made binary PLY files.
struct Bytes {
  std::string s;
  bool big = false;
  template <class T>
  Bytes& put(T v) {
    unsigned char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    if (big == (std::endian::native == std::endian::little)) std::reverse(b, b + sizeof(T));
    s.append(reinterpret_cast<const char*>(b), sizeof(T));
    return *this;
  }
};

}  // namespace

// ------------------------------------------------------------------------------------------------ round trips

TEST(IoRoundTrip, ObjPlyOffAreBitExact) {
  for (const auto& [name, m] : sample_meshes()) {
    expect_identical(m, roundtrip(m, MeshFormat::kObj), name + " obj");
    expect_identical(m, roundtrip(m, MeshFormat::kOff), name + " off");
    expect_identical(m, roundtrip(m, MeshFormat::kPly), name + " ply binary");
    WriteOptions a;
    a.ply_ascii = true;
    expect_identical(m, roundtrip(m, MeshFormat::kPly, a), name + " ply ascii");
  }
}

TEST(IoRoundTrip, StlWeldsBackToTheSameTriangles) {
  for (const auto& [name, m] : sample_meshes()) {
    expect_stl_equivalent(m, roundtrip(m, MeshFormat::kStl), name + " stl binary");
    WriteOptions a;
    a.stl_ascii = true;
    expect_stl_equivalent(m, roundtrip(m, MeshFormat::kStl, a), name + " stl ascii");
  }
  // A closed triangle mesh written to STL comes back with its exact vertex count (topology recovered).
  const Mesh s = gen::icosphere(3);
  const Mesh back = roundtrip(s, MeshFormat::kStl);
  EXPECT_EQ(back.num_vertices(), s.num_vertices());
  EXPECT_EQ(back.num_faces(), s.num_faces());
}

TEST(IoRoundTrip, StlTriangulatesPolygonsAsFans) {
  const Mesh cube = gen::cube_quads();
  const Mesh back = roundtrip(cube, MeshFormat::kStl);
  EXPECT_EQ(back.num_vertices(), 8u);
  EXPECT_EQ(back.num_faces(), 12u);
}

TEST(IoRoundTrip, PlyKeepsQualityAndColours) {
  Mesh m = gen::icosphere(1);
  for (std::size_t i = 0; i < m.num_vertices(); ++i) {
    m.vertex_quality().push_back(static_cast<float>(i) * 0.37f - 2.0f);
    m.vertex_colors().push_back({static_cast<std::uint8_t>(i * 7), static_cast<std::uint8_t>(255 - i),
                                 static_cast<std::uint8_t>(i * i)});
  }
  for (bool ascii : {false, true}) {
    WriteOptions o;
    o.ply_ascii = ascii;
    const Mesh back = roundtrip(m, MeshFormat::kPly, o);
    expect_identical(m, back, ascii ? "ascii" : "binary");
    EXPECT_EQ(back.vertex_quality(), m.vertex_quality());
    EXPECT_EQ(back.vertex_colors(), m.vertex_colors());
  }
  // Quality alone.
  Mesh q = gen::grid(3, 3);
  q.vertex_quality().assign(q.num_vertices(), 0.25f);
  const Mesh back = roundtrip(q, MeshFormat::kPly);
  EXPECT_EQ(back.vertex_quality(), q.vertex_quality());
  EXPECT_TRUE(back.vertex_colors().empty());
}

TEST(IoRoundTrip, CorpusThroughEveryFormatOnDisk) {
  if (!have_corpus()) GTEST_SKIP() << "dev corpus missing";
  const fs::path dir = temp_dir("corpus");
  auto m = read_mesh(corpus("fandisk.off"));
  ASSERT_TRUE(m.ok()) << m.error().message;
  EXPECT_EQ(m->num_vertices(), 6475u);
  EXPECT_EQ(m->num_faces(), 12946u);
  for (const char* ext : {"obj", "ply", "off", "OFF"}) {
    const std::string p = (dir / (std::string("fandisk.") + ext)).string();
    ASSERT_TRUE(write_mesh(p, *m).ok());
    auto back = read_mesh(p);
    ASSERT_TRUE(back.ok()) << back.error().message;
    expect_identical(*m, *back, ext);
  }
  const std::string stl = (dir / "fandisk.stl").string();
  ASSERT_TRUE(write_mesh(stl, *m).ok());
  auto back = read_mesh(stl);
  ASSERT_TRUE(back.ok());
  expect_stl_equivalent(*m, *back, "stl");
  fs::remove_all(dir);
}

// ------------------------------------------------------------------------------------------------------- OBJ

TEST(IoObj, IndexFormsNegativeIndicesCrlfComments) {
  const std::string text =
      "# comment\r\n"
      "mtllib a.mtl\r\n"
      "o thing\r\n"
      "v 0 0 0\r\n"
      "v 1 0 0   # trailing comment\r\n"
      "v 1 1 0 1.0\r\n"          // w is ignored
      "v 0 1 0 0.5 0.5 0.5\r\n"  // vertex colours are ignored
      "vt 0 0\r\nvt 1 0\r\nvn 0 0 1\r\n"
      "g group\r\ns off\r\nusemtl m\r\n"
      "\r\n   \t\r\n"
      "f 1 2 3\r\n"
      "f 1/1 3/2 4/1\r\n"
      "f 1//1 2//1 3//1 4//1\r\n"
      "f 4/2/1 3/1/1 2/2/1\r\n"
      "f -4 -3 -2 -1\r\n"
      "l 1 2\r\n"
      "v 2 2 2\r\n"
      "f -1 -5/1 -4//1\r\n"
      "f\t1 2\t5";  // no final newline
  const Mesh m = parse_ok(text, MeshFormat::kObj);
  ASSERT_EQ(m.num_vertices(), 5u);
  ASSERT_EQ(m.num_faces(), 7u);
  auto ids = [&](std::uint32_t f) {
    std::vector<std::uint32_t> v;
    for (VertexId x : m.face(FaceId(f))) v.push_back(x.value);
    return v;
  };
  EXPECT_EQ(ids(0), (std::vector<std::uint32_t>{0, 1, 2}));
  EXPECT_EQ(ids(1), (std::vector<std::uint32_t>{0, 2, 3}));
  EXPECT_EQ(ids(2), (std::vector<std::uint32_t>{0, 1, 2, 3}));
  EXPECT_EQ(ids(3), (std::vector<std::uint32_t>{3, 2, 1}));
  EXPECT_EQ(ids(4), (std::vector<std::uint32_t>{0, 1, 2, 3}));
  EXPECT_EQ(ids(5), (std::vector<std::uint32_t>{4, 0, 1}));
  EXPECT_EQ(ids(6), (std::vector<std::uint32_t>{0, 1, 4}));
  EXPECT_EQ(m.position(VertexId(2)), Vec3f(1, 1, 0));
  EXPECT_FALSE(m.all_triangles());
}

TEST(IoObj, NumberForms) {
  const Mesh m = parse_ok("v +1 -2. 3.5e2\nv 1E-2 .5 -0\nv 1e-60 -1e-60 7\n", MeshFormat::kObj);
  ASSERT_EQ(m.num_vertices(), 3u);
  EXPECT_EQ(m.position(VertexId(0)), Vec3f(1, -2, 350));
  EXPECT_EQ(m.position(VertexId(1)), Vec3f(0.01f, 0.5f, 0));
  EXPECT_TRUE(std::signbit(m.position(VertexId(1)).z));
  EXPECT_EQ(m.position(VertexId(2)).x, 0.0f);  // underflow rounds to zero
}

TEST(IoObj, ForwardReferencesAreAllowed) {
  const Mesh m = parse_ok("f 1 2 3\nv 0 0 0\nv 1 0 0\nv 0 1 0\n", MeshFormat::kObj);
  EXPECT_EQ(m.num_faces(), 1u);
}

TEST(IoObj, Errors) {
  expect_error("", MeshFormat::kObj, ErrorCode::kParse, "empty file");
  expect_error("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 0\n", MeshFormat::kObj, ErrorCode::kInvalidInput, "t:4:");
  expect_error("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", MeshFormat::kObj, ErrorCode::kInvalidInput, "t:4: vertex index 4");
  expect_error("v 0 0 0\nv 1 0 0\nf -1 -2 -3\n", MeshFormat::kObj, ErrorCode::kInvalidInput, "t:3:");
  expect_error("v 0 0 0\nv 1 0 0\nf -1 -2 -9223372036854775808\n", MeshFormat::kObj, ErrorCode::kInvalidInput, "t:3:");
  expect_error("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n", MeshFormat::kObj, ErrorCode::kInvalidInput, "at least 3");
  expect_error("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3x\n", MeshFormat::kObj, ErrorCode::kParse, "t:4:");
  expect_error("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/a 2 3\n", MeshFormat::kObj, ErrorCode::kParse, "t:4:");
  expect_error("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 99999999999999999999999\n", MeshFormat::kObj, ErrorCode::kParse, "t:4:");
  expect_error("v 0 0\n", MeshFormat::kObj, ErrorCode::kParse, "t:1: expected 3 vertex coordinates");
  expect_error("v 0 0 nan\n", MeshFormat::kObj, ErrorCode::kInvalidInput, "not finite");
  expect_error("v 0 0 1e39\n", MeshFormat::kObj, ErrorCode::kInvalidInput, "not finite");
  expect_error("v 0 0 inf\n", MeshFormat::kObj, ErrorCode::kInvalidInput, "not finite");
  expect_error("v 1 2 3.1+e2\n", MeshFormat::kObj, ErrorCode::kParse, "t:1:");
  expect_error("# ok\n\nhello world\n", MeshFormat::kObj, ErrorCode::kParse, "t:3: expected an OBJ statement");
  expect_error("\x7f" "ELF\x02\x01", MeshFormat::kObj, ErrorCode::kParse, "t:1:");
}

TEST(IoObj, CommentsOnlyIsAnEmptyMesh) {
  const Mesh m = parse_ok("# nothing here\n\n", MeshFormat::kObj);
  EXPECT_EQ(m.num_vertices(), 0u);
  EXPECT_EQ(m.num_faces(), 0u);
}

// ------------------------------------------------------------------------------------------------------- PLY

namespace {

// The same tetrahedron-with-a-quad mesh in every PLY variant below.
const float kPlyPos[4][3] = {{0.5f, -1.25f, 3.0f}, {1e-3f, 2.0f, -0.0f}, {7.0f, 8.0f, 9.0f}, {-1.0f, -2.0f, 1e6f}};
const std::vector<std::vector<std::uint32_t>> kPlyFaces = {{0, 1, 2}, {0, 3, 1}, {1, 3, 2, 0}};

void expect_ply_mesh(const Mesh& m, bool colors, bool quality) {
  ASSERT_EQ(m.num_vertices(), 4u);
  ASSERT_EQ(m.num_faces(), 3u);
  for (std::uint32_t i = 0; i < 4; ++i)
    EXPECT_TRUE(same_bits(m.position(VertexId(i)), Vec3f(kPlyPos[i][0], kPlyPos[i][1], kPlyPos[i][2]))) << i;
  for (std::uint32_t f = 0; f < 3; ++f) {
    const auto fv = m.face(FaceId(f));
    ASSERT_EQ(fv.size(), kPlyFaces[f].size());
    for (std::size_t k = 0; k < fv.size(); ++k) EXPECT_EQ(fv[k].value, kPlyFaces[f][k]);
  }
  if (colors) {
    ASSERT_EQ(m.vertex_colors().size(), 4u);
    for (std::uint32_t i = 0; i < 4; ++i)
      EXPECT_EQ(m.vertex_colors()[i], (std::array<std::uint8_t, 3>{static_cast<std::uint8_t>(10 * i), 200,
                                                                    static_cast<std::uint8_t>(255 - i)}));
  }
  if (quality) {
    ASSERT_EQ(m.vertex_quality().size(), 4u);
    for (std::uint32_t i = 0; i < 4; ++i) EXPECT_EQ(m.vertex_quality()[i], 0.5f * static_cast<float>(i));
  }
}

// Odd header: properties out of order, mixed types (z is double, y is short-free float, x float), colours
// interleaved, extra properties, an extra element before and after the faces, faces with an extra scalar and an
// extra list, and a ushort/uint index list.
const char* kOddHeader =
    "ply\n"
    "format {} 1.0\n"
    "comment made by hand\n"
    "obj_info odd property order\n"
    "element vertex 4\n"
    "property uchar red\n"
    "property double z\n"
    "property float nx\n"
    "property float y\n"
    "property list uchar short junk\n"
    "property uint8 green\n"
    "property float32 x\n"
    "property float quality\n"
    "property uchar blue\n"
    "element material 2\n"
    "property int id\n"
    "property list int char name\n"
    "element face 3\n"
    "property int flags\n"
    "property list ushort uint vertex_indices\n"
    "property list uchar float texcoord\n"
    "element edge 1\n"
    "property int vertex1\n"
    "property int vertex2\n"
    "end_header\n";

std::string odd_binary(bool big) {
  Bytes b;
  b.big = big;
  b.s = fmt::format(fmt::runtime(kOddHeader), big ? "binary_big_endian" : "binary_little_endian");
  for (std::uint32_t i = 0; i < 4; ++i) {
    b.put(static_cast<std::uint8_t>(10 * i));
    b.put(static_cast<double>(kPlyPos[i][2]));
    b.put(1.0f);
    b.put(kPlyPos[i][1]);
    b.put(static_cast<std::uint8_t>(i)); // junk list of i shorts
    for (std::uint32_t k = 0; k < i; ++k) b.put(static_cast<std::int16_t>(-1));
    b.put(static_cast<std::uint8_t>(200));
    b.put(kPlyPos[i][0]);
    b.put(0.5f * static_cast<float>(i));
    b.put(static_cast<std::uint8_t>(255 - i));
  }
  for (int m = 0; m < 2; ++m) {
    b.put(static_cast<std::int32_t>(m));
    b.put(static_cast<std::int32_t>(3));
    b.put('a').put('b').put('c');
  }
  for (const auto& f : kPlyFaces) {
    b.put(static_cast<std::int32_t>(-7));
    b.put(static_cast<std::uint16_t>(f.size()));
    for (std::uint32_t v : f) b.put(v);
    b.put(static_cast<std::uint8_t>(2)).put(0.25f).put(0.75f);
  }
  b.put(static_cast<std::int32_t>(0)).put(static_cast<std::int32_t>(1));
  return b.s;
}

std::string odd_ascii() {
  std::string s = fmt::format(fmt::runtime(kOddHeader), "ascii");
  for (std::uint32_t i = 0; i < 4; ++i) {
    s += fmt::format("{} {} 1 {} {}", 10 * i, static_cast<double>(kPlyPos[i][2]), kPlyPos[i][1], i);
    for (std::uint32_t k = 0; k < i; ++k) s += " -1";
    s += fmt::format(" 200 {} {} {}\r\n", kPlyPos[i][0], 0.5f * static_cast<float>(i), 255 - i);
  }
  s += "0 3 97 98 99\n1 3 97 98 99\n";
  for (const auto& f : kPlyFaces) {
    s += fmt::format("-7 {}", f.size());
    for (std::uint32_t v : f) s += fmt::format(" {}", v);
    s += " 2 0.25 0.75\n";
  }
  s += "0 1\n";
  return s;
}

}  // namespace

TEST(IoPly, OddPropertyOrderAndTypesInAllThreeEncodings) {
  expect_ply_mesh(parse_ok(odd_binary(false), MeshFormat::kPly), true, true);
  expect_ply_mesh(parse_ok(odd_binary(true), MeshFormat::kPly), true, true);
  expect_ply_mesh(parse_ok(odd_ascii(), MeshFormat::kPly), true, true);
}

TEST(IoPly, ListTypesAndVertexIndexName) {
  // Every integer count type x every integer index type, big-endian, face list named vertex_index.
  const char* types[] = {"char", "uchar", "short", "ushort", "int", "uint", "int8", "uint16", "int32"};
  for (const char* ct : types) {
    for (const char* it : types) {
      Bytes b;
      b.big = true;
      b.s = fmt::format("ply\nformat binary_big_endian 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
                        "property float z\nelement face 3\nproperty list {} {} vertex_index\nend_header\n",
                        ct, it);
      for (auto& p : kPlyPos) b.put(p[0]).put(p[1]).put(p[2]);
      auto put_int = [&](const char* t, std::uint32_t v) {
        const std::string_view s(t);
        if (s == "char" || s == "int8") b.put(static_cast<std::int8_t>(v));
        else if (s == "uchar") b.put(static_cast<std::uint8_t>(v));
        else if (s == "short") b.put(static_cast<std::int16_t>(v));
        else if (s == "ushort" || s == "uint16") b.put(static_cast<std::uint16_t>(v));
        else if (s == "int" || s == "int32") b.put(static_cast<std::int32_t>(v));
        else b.put(v);
      };
      for (const auto& f : kPlyFaces) {
        put_int(ct, static_cast<std::uint32_t>(f.size()));
        for (std::uint32_t v : f) put_int(it, v);
      }
      SCOPED_TRACE(std::string(ct) + " " + it);
      expect_ply_mesh(parse_ok(b.s, MeshFormat::kPly), false, false);
    }
  }
}

TEST(IoPly, DoubleCoordinatesAndFloatColours) {
  const std::string s =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty double x\nproperty double y\nproperty double z\n"
      "property float red\nproperty float green\nproperty float blue\nelement face 1\n"
      "property list uchar int vertex_indices\nend_header\n"
      "0 0 0 1 0 0.5\n1 0 0 0 1 0\n0 1 0.1 0 0 1\n3 0 1 2\n";
  const Mesh m = parse_ok(s, MeshFormat::kPly);
  ASSERT_EQ(m.num_vertices(), 3u);
  EXPECT_EQ(m.position(VertexId(2)).z, 0.1f);
  ASSERT_EQ(m.vertex_colors().size(), 3u);
  EXPECT_EQ(m.vertex_colors()[0], (std::array<std::uint8_t, 3>{255, 0, 128}));
}

TEST(IoPly, EmptyAndPointCloud) {
  const Mesh e = parse_ok("ply\r\nformat binary_little_endian 1.0\r\nelement vertex 0\r\nproperty float x\r\n"
                          "property float y\r\nproperty float z\r\nelement face 0\r\n"
                          "property list uchar int vertex_indices\r\nend_header\r\n",
                          MeshFormat::kPly);
  EXPECT_EQ(e.num_vertices(), 0u);
  EXPECT_EQ(e.num_faces(), 0u);
  const Mesh pc = parse_ok("ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
                           "property float z\nend_header\n1 2 3\n4 5 6\n",
                           MeshFormat::kPly);
  EXPECT_EQ(pc.num_vertices(), 2u);
  EXPECT_EQ(pc.num_faces(), 0u);
}

TEST(IoPly, Errors) {
  const std::string head = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                           "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
  const std::string verts = "0 0 0\n1 0 0\n0 1 0\n";
  expect_error("", MeshFormat::kPly, ErrorCode::kParse, "empty file");
  expect_error("plyx\n", MeshFormat::kPly, ErrorCode::kParse, "t:1:");
  expect_error("ply\nformat ascii 1.0\n", MeshFormat::kPly, ErrorCode::kTruncated, "end_header");
  expect_error("ply\nformat ascii 2.0\nend_header\n", MeshFormat::kPly, ErrorCode::kUnsupported, "t:2:");
  expect_error("ply\nformat text 1.0\nend_header\n", MeshFormat::kPly, ErrorCode::kParse, "t:2:");
  expect_error("ply\nformat ascii 1.0\nelement vertex 1\nproperty flot x\nend_header\n", MeshFormat::kPly,
               ErrorCode::kParse, "t:4:");
  expect_error("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n0 0\n",
               MeshFormat::kPly, ErrorCode::kParse, "x, y and z");
  expect_error("ply\nformat ascii 1.0\nproperty float x\nend_header\n", MeshFormat::kPly, ErrorCode::kParse, "t:3:");
  expect_error("ply\nformat ascii 1.0\nelement vertex -1\nend_header\n", MeshFormat::kPly, ErrorCode::kParse, "t:3:");
  expect_error("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
               "element face 1\nproperty int flags\nend_header\n0 0 0\n1\n",
               MeshFormat::kPly, ErrorCode::kParse, "vertex_indices");
  expect_error(head + verts + "3 0 1 3\n", MeshFormat::kPly, ErrorCode::kInvalidInput, "t:13:");
  expect_error(head + verts + "3 0 1 -1\n", MeshFormat::kPly, ErrorCode::kInvalidInput, "out of range");
  expect_error(head + verts + "2 0 1\n", MeshFormat::kPly, ErrorCode::kInvalidInput, "at least 3");
  expect_error(head + verts + "3 0 1\n", MeshFormat::kPly, ErrorCode::kTruncated, "t:14: file ends inside face");
  expect_error(head + verts + "3 0 1 x\n", MeshFormat::kPly, ErrorCode::kParse, "t:13: expected an integer");
  expect_error(head + "0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n", MeshFormat::kPly, ErrorCode::kInvalidInput, "t:11:");
  // A huge count with a tiny body: refused before allocating.
  expect_error("ply\nformat binary_little_endian 1.0\nelement vertex 400000000\nproperty float x\n"
               "property float y\nproperty float z\nend_header\n0123456789ab",
               MeshFormat::kPly, ErrorCode::kTruncated, "t:3:");
  expect_error("ply\nformat ascii 1.0\nelement vertex 100000000\nproperty float x\nproperty float y\n"
               "property float z\nend_header\n0 0 0\n",
               MeshFormat::kPly, ErrorCode::kTruncated, "t:3:");
  // Binary truncation reports a byte offset.
  std::string bin = odd_binary(false);
  bin.resize(bin.size() - 20);  // inside the last face record
  expect_error(bin, MeshFormat::kPly, ErrorCode::kTruncated, "t: byte ");
  // A face list that claims 2^32-1 entries.
  Bytes b;
  b.s = "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
        "property float z\nelement face 1\nproperty list uint int vertex_indices\nend_header\n";
  for (int i = 0; i < 9; ++i) b.put(0.0f);
  b.put(0xffffffffu).put(0).put(1).put(2);
  expect_error(b.s, MeshFormat::kPly, ErrorCode::kTruncated, "t: byte ");
}

// ------------------------------------------------------------------------------------------------------- OFF

TEST(IoOff, HeaderVariants) {
  const char* tri = "0 0 0\n1 0 0\n0 1 0\n1 1 1\n";
  struct Case {
    std::string text;
    std::size_t v, f;
  };
  const std::vector<Case> cases = {
      {std::string("OFF\n4 2 0\n") + tri + "3 0 1 2\n3 1 3 2\n", 4, 2},
      {std::string("OFF 4 2 0\n") + tri + "3 0 1 2\n3 1 3 2\n", 4, 2},
      {std::string("OFF\r\n4 2\r\n") + "0 0 0\r\n1 0 0\r\n0 1 0\r\n1 1 1\r\n3 0 1 2\r\n3 1 3 2\r\n", 4, 2},
      {std::string("# leading comment\nOFF # keyword\n# between\n\n4 2 5 # counts\n") + tri +
           "# a comment line\n3 0 1 2 # face\n3 1 3 2", 4, 2},
      {"COFF\n4 2 0\n0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n0 1 0 0 0 255 255\n1 1 1 1 1 1 1\n"
       "3 0 1 2 255 0 0\n3 1 3 2 0.5 0.5 0.5 1\n", 4, 2},
      {"NOFF\n4 1 0\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 0 1\n1 1 1 0 0 1\n4 0 1 3 2\n", 4, 1},
      {"STCNOFF\n3 1 0\n0 0 0 0 0 1 1 1 1 1 0 0\n1 0 0 0 0 1 1 1 1 1 1 0\n0 1 0 0 0 1 1 1 1 1 0 1\n3 0 1 2\n", 3, 1},
      {"OFF\n0 0 0\n", 0, 0},
      {"OFF\n3 0 0\n1 2 3\n4 5 6\n7 8 9\n", 3, 0},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.text.substr(0, 20));
    const Mesh m = parse_ok(c.text, MeshFormat::kOff);
    EXPECT_EQ(m.num_vertices(), c.v);
    EXPECT_EQ(m.num_faces(), c.f);
  }
  const Mesh m = parse_ok(cases[4].text, MeshFormat::kOff);
  EXPECT_EQ(m.position(VertexId(3)), Vec3f(1, 1, 1));
  EXPECT_EQ(m.face(FaceId(1))[1].value, 3u);
}

TEST(IoOff, Errors) {
  expect_error("", MeshFormat::kOff, ErrorCode::kParse, "empty file");
  expect_error("   \n# only a comment\n", MeshFormat::kOff, ErrorCode::kParse, "expected an OFF keyword");
  expect_error("PLY\n", MeshFormat::kOff, ErrorCode::kParse, "t:1:");
  expect_error("4OFF\n1 0 0\n0 0 0 1\n", MeshFormat::kOff, ErrorCode::kUnsupported, "t:1:");
  expect_error("OFF BINARY\n", MeshFormat::kOff, ErrorCode::kUnsupported, "binary");
  expect_error("OFF\n3\n", MeshFormat::kOff, ErrorCode::kTruncated, "counts");
  expect_error("OFF\n3 x\n", MeshFormat::kOff, ErrorCode::kParse, "t:2:");
  expect_error("OFF\n3 1 0 7\n", MeshFormat::kOff, ErrorCode::kParse, "t:2:");
  expect_error("OFF\n353535235358 6 0\n0 0 0\n", MeshFormat::kOff, ErrorCode::kTruncated, "t:2: header declares");
  expect_error("OFF\n3 1\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n", MeshFormat::kOff, ErrorCode::kInvalidInput, "t:6:");
  expect_error("OFF\n3 1\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n", MeshFormat::kOff, ErrorCode::kInvalidInput, "at least 3");
  expect_error("OFF\n3 1\n0 0 0\n1 0 0\n0 1 0\n3 0 1 -2\n", MeshFormat::kOff, ErrorCode::kParse, "t:6:");
  expect_error("OFF\n3 1\n0 0 0\n1 0 inf\n0 1 0\n3 0 1 2\n", MeshFormat::kOff, ErrorCode::kInvalidInput, "t:4:");
  expect_error("OFF\n3 1\n0 0 0\n1 0 0\n0 1 0\n9999999 0 1 2\n", MeshFormat::kOff, ErrorCode::kTruncated, "t:6:");
  expect_error("OFF\n3 2\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 1\n", MeshFormat::kOff, ErrorCode::kTruncated, "t:8:");
}

// ------------------------------------------------------------------------------------------------------- STL

namespace {

// The 12 triangles of a unit cube (outward).
std::vector<std::array<Vec3f, 3>> cube_triangles() {
  const Mesh c = gen::cube_quads();
  std::vector<std::array<Vec3f, 3>> t;
  for (std::uint32_t f = 0; f < c.num_faces(); ++f) {
    const auto fv = c.face(FaceId(f));
    t.push_back({c.position(fv[0]), c.position(fv[1]), c.position(fv[2])});
    t.push_back({c.position(fv[0]), c.position(fv[2]), c.position(fv[3])});
  }
  return t;
}

}  // namespace

TEST(IoStl, AsciiCubeWeldsToEightVertices) {
  std::string s = "solid cube\n";
  for (const auto& t : cube_triangles()) {
    s += "  facet normal 0 0 0\n    outer loop\n";
    for (const Vec3f& p : t) s += fmt::format("      vertex {} {} {}\n", p.x, p.y, p.z);
    s += "    endloop\n  endfacet\n";
  }
  s += "endsolid cube\r\n";
  const Mesh m = parse_ok(s, MeshFormat::kStl);
  EXPECT_EQ(m.num_vertices(), 8u);
  EXPECT_EQ(m.num_faces(), 12u);
  // Several solids in one file are merged.
  const Mesh two = parse_ok(s + s, MeshFormat::kStl);
  EXPECT_EQ(two.num_vertices(), 8u);
  EXPECT_EQ(two.num_faces(), 24u);
}

TEST(IoStl, BinaryCubeWeldsToEightVertices) {
  for (const char* header : {"binary cube", "solid but actually binary"}) {
    Bytes b;
    b.s = header;
    b.s.resize(80, '\0');
    const auto tris = cube_triangles();
    b.put(static_cast<std::uint32_t>(tris.size()));
    for (const auto& t : tris) {
      b.put(0.0f).put(0.0f).put(1.0f);
      for (const Vec3f& p : t) b.put(p.x).put(p.y).put(p.z);
      b.put(static_cast<std::uint16_t>(0));
    }
    const Mesh m = parse_ok(b.s, MeshFormat::kStl);
    EXPECT_EQ(m.num_vertices(), 8u) << header;
    EXPECT_EQ(m.num_faces(), 12u) << header;
    // First-seen order.
    EXPECT_EQ(m.position(VertexId(0)), tris[0][0]);
    EXPECT_EQ(m.position(VertexId(1)), tris[0][1]);
  }
}

TEST(IoStl, WeldIsExactNotApproximate) {
  // Positions differing in the last bit, and +0 / -0, stay distinct.
  Mesh m;
  m.add_vertex({0, 0, 0});
  m.add_vertex({1, 0, 0});
  m.add_vertex({0, 1, 0});
  m.add_vertex({std::nextafter(1.0f, 2.0f), 0, 0});
  m.add_vertex({-0.0f, 0, 0});
  m.add_triangle(0, 1, 2);
  m.add_triangle(4, 3, 2);
  const Mesh back = roundtrip(m, MeshFormat::kStl);
  EXPECT_EQ(back.num_vertices(), 5u);
}

TEST(IoStl, Errors) {
  expect_error("", MeshFormat::kStl, ErrorCode::kParse, "empty file");
  expect_error("solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nendloop\nendfacet\nendsolid\n",
               MeshFormat::kStl, ErrorCode::kInvalidInput, "at least 3");
  expect_error("solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0\n", MeshFormat::kStl,
               ErrorCode::kTruncated, "t:6:");
  expect_error("solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0\nendloop\n", MeshFormat::kStl,
               ErrorCode::kParse, "t:6: expected a vertex coordinate, found 'endloop'");
  expect_error("solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 1 1 nan\n",
               MeshFormat::kStl, ErrorCode::kInvalidInput, "t:6:");
  expect_error("solid x\nfacet normal 0 0 1\nouter loop\n", MeshFormat::kStl, ErrorCode::kTruncated, "t:4:");
  expect_error("solid x\nendsolid x\ngarbage\n", MeshFormat::kStl, ErrorCode::kParse, "t:3:");
  expect_error("short", MeshFormat::kStl, ErrorCode::kTruncated, "t: byte ");
  std::string bin(80, 'h');
  Bytes b;
  b.put(static_cast<std::uint32_t>(1000000));
  expect_error(bin + b.s + std::string(100, '\0'), MeshFormat::kStl, ErrorCode::kTruncated,
               "t: byte 80: header declares 1000000 triangles");
  Bytes nan;
  nan.s = bin;
  nan.put(static_cast<std::uint32_t>(1));
  for (int i = 0; i < 11; ++i) nan.put(0.0f);
  nan.put(std::numeric_limits<float>::quiet_NaN()).put(static_cast<std::uint16_t>(0));
  expect_error(nan.s, MeshFormat::kStl, ErrorCode::kInvalidInput, "non-finite");
}

// -------------------------------------------------------------------------------------- bad, cut, corrupted

TEST(IoRobustness, AssimpInvalidModels) {
  const fs::path dir = "/usr/share/assimp/models/invalid";
  if (!fs::exists(dir)) GTEST_SKIP() << "assimp-testmodels not installed";
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    ++files;
    const std::string path = e.path().string();
    auto m = read_mesh(path);  // by extension (most are not mesh formats: a clean kUnsupported)
    if (m.ok()) {
      EXPECT_TRUE(m->validate().ok()) << path;
    } else {
      EXPECT_EQ(m.error().message.find('\n'), std::string::npos);
    }
    auto bytes = read_file(path);
    ASSERT_TRUE(bytes.ok()) << path;
    for (MeshFormat f : {MeshFormat::kObj, MeshFormat::kPly, MeshFormat::kOff, MeshFormat::kStl}) {
      auto r = read_mesh_from_memory(as_bytes(*bytes), f, path);
      if (r.ok()) {
        EXPECT_TRUE(r->validate().ok()) << path << " as " << to_string(f);
      }
    }
  }
  EXPECT_GE(files, 10);
  // The ones aimed at our formats must be errors.
  for (const char* f : {"OutOfMemory.off", "empty.obj", "empty.off", "empty.ply", "malformed.obj", "malformed2.obj"})
    EXPECT_FALSE(read_mesh((dir / f).string()).ok()) << f;
}

TEST(IoRobustness, AssimpValidModelsRead) {
  const fs::path dir = "/usr/share/assimp/models";
  if (!fs::exists(dir / "STL")) GTEST_SKIP() << "assimp-testmodels not installed";
  const std::map<std::string, std::pair<std::size_t, std::size_t>> expect = {
      {"PLY/cube.ply", {8, 6}},           {"PLY/cube_binary.ply", {8, 12}},       {"OFF/Cube.off", {8, 6}},
      {"OBJ/box.obj", {8, 6}},            {"STL/triangle.stl", {3, 1}},          {"STL/Spider_binary.stl", {722, 1368}},
      {"STL/Spider_ascii.stl", {722, 1368}}, {"STL/triangle_with_two_solids.stl", {6, 2}}};
  for (const auto& [rel, vf] : expect) {
    if (!fs::exists(dir / rel)) continue;
    auto m = read_mesh((dir / rel).string());
    ASSERT_TRUE(m.ok()) << m.error().message;
    EXPECT_EQ(m->num_vertices(), vf.first) << rel;
    EXPECT_EQ(m->num_faces(), vf.second) << rel;
  }
}

namespace {

// Every reader on `bytes` must return a clean error or a mesh that validates. Returns true when accepted.
bool accepted(std::span<const std::uint8_t> bytes, MeshFormat f) {
  auto r = read_mesh_from_memory(bytes, f, "cut");
  if (!r.ok()) {
    EXPECT_FALSE(r.error().message.empty());
    EXPECT_EQ(r.error().message.find('\n'), std::string::npos);
    return false;
  }
  EXPECT_TRUE(r->validate().ok());
  return true;
}

// Small versions of corpus meshes in every encoding.
std::vector<std::pair<std::string, std::string>> encoded_corpus(const Mesh& m) {
  std::vector<std::pair<std::string, std::string>> out;
  WriteOptions ascii;
  ascii.ply_ascii = ascii.stl_ascii = true;
  out.emplace_back("obj", *write_mesh_to_memory(m, MeshFormat::kObj));
  out.emplace_back("off", *write_mesh_to_memory(m, MeshFormat::kOff));
  out.emplace_back("ply", *write_mesh_to_memory(m, MeshFormat::kPly));
  out.emplace_back("ply", *write_mesh_to_memory(m, MeshFormat::kPly, ascii));
  out.emplace_back("stl", *write_mesh_to_memory(m, MeshFormat::kStl));
  out.emplace_back("stl", *write_mesh_to_memory(m, MeshFormat::kStl, ascii));
  return out;
}

MeshFormat fmt_of(const std::string& s) { return *format_from_path("x." + s); }

// The first `faces` faces of a mesh, with its vertices (others are kept, unreferenced, to exercise that too).
Mesh crop(const Mesh& m, std::size_t faces, std::size_t max_vertices) {
  Mesh c;
  std::vector<std::uint32_t> remap(m.num_vertices(), ~0u);
  std::vector<VertexId> f;
  for (std::uint32_t i = 0; i < m.num_faces() && c.num_faces() < faces; ++i) {
    f.clear();
    for (VertexId v : m.face(FaceId(i))) {
      if (remap[v.value] == ~0u) {
        if (c.num_vertices() >= max_vertices) break;
        remap[v.value] = c.add_vertex(m.position(v)).value;
      }
      f.push_back(VertexId(remap[v.value]));
    }
    if (f.size() == m.face_degree(FaceId(i))) c.add_face(f);
  }
  return c;
}

}  // namespace

TEST(IoRobustness, TruncatedCorpusFiles) {
  if (!have_corpus()) GTEST_SKIP() << "dev corpus missing";
  int cases = 0, accepted_prefixes = 0, obj_accepted = 0;
  for (const char* name : {"cow.off", "elephant-with-holes.off", "mushroom.off"}) {
    auto full = read_file(corpus(name));
    ASSERT_TRUE(full.ok());
    // The original file, cut at many points.
    const std::size_t n = full->size();
    for (std::size_t cut = 0; cut < n; cut += (cut < 256 ? 1 : n / 64 + 7)) {
      accepted_prefixes += accepted(as_bytes(std::string_view(*full).substr(0, cut)), MeshFormat::kOff);
      ++cases;
    }
    auto m = read_mesh(corpus(name));
    ASSERT_TRUE(m.ok());
    for (const auto& [ext, bytes] : encoded_corpus(crop(*m, 300, 400))) {
      const std::size_t len = bytes.size();
      for (std::size_t cut = 0; cut < len; cut += (cut < 200 ? 3 : len / 40 + 1)) {
        const bool ok = accepted(as_bytes(std::string_view(bytes).substr(0, cut)), fmt_of(ext));
        if (ext == "obj" && cut > 0) obj_accepted += ok;
        ++cases;
      }
    }
  }
  EXPECT_GT(cases, 1000);
  EXPECT_EQ(accepted_prefixes, 0);  // an OFF prefix always misses declared content
  EXPECT_GT(obj_accepted, 0);       // an OBJ cut inside the vertex block is still a valid (smaller) mesh
}

TEST(IoRobustness, ByteFlippedCorpusFiles) {
  if (!have_corpus()) GTEST_SKIP() << "dev corpus missing";
  std::mt19937_64 rng(20260214);
  int cases = 0, rejected = 0;
  for (const char* name : {"knot1.off", "horizons.off"}) {
    auto m = read_mesh(corpus(name));
    ASSERT_TRUE(m.ok());
    for (const auto& [ext, bytes] : encoded_corpus(crop(*m, 200, 300))) {
      for (int trial = 0; trial < 60; ++trial) {
        std::string b = bytes;
        const int flips = 1 + static_cast<int>(rng() % 8);
        for (int k = 0; k < flips; ++k) {
          // Half the flips in the first 512 bytes (headers, counts), half anywhere.
          const std::size_t range = (k % 2 == 0) ? std::min<std::size_t>(b.size(), 512) : b.size();
          const std::size_t at = rng() % range;
          const std::uint64_t how = rng();
          if (how % 3 == 0) b[at] = static_cast<char>(how >> 8);
          else if (how % 3 == 1) b[at] = "0123456789-. \n#e/"[(how >> 8) % 17];
          else b[at] ^= static_cast<char>(1 << ((how >> 8) % 8));
        }
        rejected += !accepted(as_bytes(b), fmt_of(ext));
        ++cases;
      }
    }
  }
  EXPECT_EQ(cases, 2 * 6 * 60);
  EXPECT_GT(rejected, 0);
}

// ----------------------------------------------------------------------------------------- files and writes

TEST(IoFiles, FormatFromPath) {
  EXPECT_EQ(*format_from_path("a/b.OBJ"), MeshFormat::kObj);
  EXPECT_EQ(*format_from_path("x.Ply"), MeshFormat::kPly);
  EXPECT_EQ(*format_from_path("dir.off/x.stl"), MeshFormat::kStl);
  EXPECT_EQ(format_from_path("x.3ds").error().code, ErrorCode::kUnsupported);
  EXPECT_EQ(format_from_path("noext").error().code, ErrorCode::kUnsupported);
  EXPECT_EQ(format_from_path("dir.off/noext").error().code, ErrorCode::kUnsupported);
  EXPECT_EQ(read_mesh("-").error().code, ErrorCode::kUnsupported);  // stdin needs a format
}

TEST(IoFiles, ReadFileErrors) {
  const fs::path dir = temp_dir("read");
  EXPECT_EQ(read_file((dir / "missing.obj").string()).error().code, ErrorCode::kIo);
  EXPECT_EQ(read_mesh((dir / "missing.obj").string()).error().code, ErrorCode::kIo);
  EXPECT_EQ(read_file(dir.string()).error().code, ErrorCode::kIo);
  ASSERT_TRUE(write_file_atomic((dir / "f.bin").string(), std::string(1000, 'x')).ok());
  EXPECT_EQ(read_file((dir / "f.bin").string(), 999).error().code, ErrorCode::kLimit);
  auto ok = read_file((dir / "f.bin").string(), 1000);
  ASSERT_TRUE(ok.ok());
  EXPECT_EQ(*ok, std::string(1000, 'x'));
  auto empty_path = dir / "empty.off";
  ASSERT_TRUE(write_file_atomic(empty_path.string(), "").ok());
  auto e = read_mesh(empty_path.string());
  ASSERT_FALSE(e.ok());
  EXPECT_NE(e.error().message.find(empty_path.string()), std::string::npos);
  fs::remove_all(dir);
}

TEST(IoFiles, AtomicWrites) {
  const fs::path dir = temp_dir("atomic");
  auto listing = [&] {
    std::set<std::string> s;
    for (const auto& e : fs::directory_iterator(dir)) s.insert(e.path().filename().string());
    return s;
  };
  // Missing directory: fails, creates nothing.
  const fs::path missing = dir / "no_such_dir" / "out.obj";
  Status s = write_mesh(missing.string(), gen::cube_quads());
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().code, ErrorCode::kIo);
  EXPECT_FALSE(fs::exists(dir / "no_such_dir"));
  EXPECT_TRUE(listing().empty());
  // Target is a directory: rename fails, the temporary is removed.
  fs::create_directories(dir / "target.ply");
  s = write_mesh((dir / "target.ply").string(), gen::cube_quads());
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(listing(), std::set<std::string>{"target.ply"});
  EXPECT_TRUE(fs::is_empty(dir / "target.ply"));
  // An invalid mesh is refused before any file is created.
  Mesh bad = gen::cube_quads();
  bad.position(VertexId(0)).x = std::numeric_limits<float>::quiet_NaN();
  s = write_mesh((dir / "bad.off").string(), bad);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().code, ErrorCode::kInvalidInput);
  EXPECT_EQ(listing(), std::set<std::string>{"target.ply"});
  // Success replaces an existing file and leaves only the target.
  ASSERT_TRUE(write_file_atomic((dir / "a.off").string(), "old contents").ok());
  ASSERT_TRUE(write_mesh((dir / "a.off").string(), gen::cube_quads()).ok());
  EXPECT_EQ(listing(), (std::set<std::string>{"a.off", "target.ply"}));
  auto back = read_mesh((dir / "a.off").string());
  ASSERT_TRUE(back.ok());
  expect_identical(gen::cube_quads(), *back, "replaced");
  // Unknown extension: refused, nothing written.
  EXPECT_EQ(write_mesh((dir / "a.xyz").string(), gen::cube_quads()).error().code, ErrorCode::kUnsupported);
  EXPECT_EQ(listing(), (std::set<std::string>{"a.off", "target.ply"}));
  fs::remove_all(dir);
}

// ---------------------------------------------------------------------------------------------------- CLI

TEST(IoCli, ConvertCorpusFile) {
  if (!have_corpus()) GTEST_SKIP() << "dev corpus missing";
  const fs::path dir = temp_dir("cli");
  auto orig = read_mesh(corpus("bones.off"));
  ASSERT_TRUE(orig.ok());
  for (const char* out : {"bones.ply", "bones.obj", "bones.off"}) {
    const std::string p = (dir / out).string();
    const auto r = tessera::testing::run_tessera("convert '" + corpus("bones.off") + "' '" + p + "'", p);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_TRUE(r.err.empty()) << r.err;
    auto back = read_mesh(p);
    ASSERT_TRUE(back.ok()) << back.error().message;
    expect_identical(*orig, *back, out);
  }
  // ascii PLY through the flag, then PLY -> STL -> OFF.
  const std::string ply = (dir / "ascii.ply").string();
  auto r = tessera::testing::run_tessera("convert --ascii '" + corpus("bones.off") + "' '" + ply + "'", ply);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(tessera::testing::slurp(ply).find("format ascii 1.0"), 4u);
  const std::string stl = (dir / "bones.stl").string();
  r = tessera::testing::run_tessera("convert '" + ply + "' '" + stl + "'", stl);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto back = read_mesh(stl);
  ASSERT_TRUE(back.ok());
  expect_stl_equivalent(*orig, *back, "cli stl");
  // stdin -> stdout.
  const std::string piped = (dir / "piped.ply").string();
  const std::string cmd = std::string("'") + TESSERA_BINARY + "' convert --from off --to ply - - <'" +
                          corpus("bones.off") + "' >'" + piped + "'";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  back = read_mesh(piped);
  ASSERT_TRUE(back.ok()) << back.error().message;
  expect_identical(*orig, *back, "stdin/stdout");
  r = tessera::testing::run_tessera("convert - '" + (dir / "x.obj").string() + "'", ply);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_EQ(r.err, "tessera: <stdin>: reading stdin needs --from FORMAT\n");
  fs::remove_all(dir);
}

TEST(IoCli, ConvertGarbageFails) {
  const fs::path dir = temp_dir("cli_bad");
  const std::string garbage = (dir / "garbage.ply").string();
  ASSERT_TRUE(write_file_atomic(garbage, std::string("\x89PNG\r\n\x1a\n not a mesh at all", 26)).ok());
  const std::string out = (dir / "out.obj").string();
  for (const std::string& in : {garbage, (dir / "missing.off").string()}) {
    const auto r = tessera::testing::run_tessera("convert '" + in + "' '" + out + "'", out);
    EXPECT_NE(r.exit_code, 0);
    EXPECT_EQ(r.err.rfind("tessera: ", 0), 0u) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_NE(r.err.find(in), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(out));
  }
  // Unknown output extension: fails, nothing written.
  const std::string cube = (dir / "cube.off").string();
  ASSERT_TRUE(write_mesh(cube, gen::cube_quads()).ok());
  const auto r = tessera::testing::run_tessera("convert '" + cube + "' '" + (dir / "cube.xyz").string() + "'", out);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_EQ(r.err.rfind("tessera: ", 0), 0u) << r.err;
  EXPECT_FALSE(fs::exists(dir / "cube.xyz"));
  fs::remove_all(dir);
}
