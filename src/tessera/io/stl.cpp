// STL (stereolithography) reader and writer, ascii and binary, with exact vertex welding.
//
// Follows the 3D Systems "StereoLithography Interface Specification" (1989/1992): binary files are an 80-byte
// header, a uint32 triangle count and 50-byte records (normal, three vertices as little-endian float32, a
// uint16 attribute); ascii files are `solid` / `facet normal` / `outer loop` / `vertex x y z` ... `endsolid`.
// STL stores every triangle with its own three corners, so the reader welds corners whose positions are
// bit-identical (an open-addressing hash table keyed on the 96 position bits; O(n), first-seen order), which
// recovers the topology of the mesh that was written. Departures: several solids in one ascii file are merged;
// a facet loop with more than 3 vertices is kept as one polygon; normals and attributes are ignored. Binary is
// detected by size (84 + 50 n bytes) unless the file starts with "solid" and its first bytes are all text.
// The writer fan-triangulates n-gons (STL holds only triangles) and writes normalised face normals.
#include <array>
#include <bit>
#include <vector>

#include "tessera/io/detail/formats.h"
#include "tessera/io/detail/parse_util.h"

namespace tessera::io::detail {
namespace {

// Welds positions by exact bit pattern. Capacity is fixed up front (a power of two >= 2 * expected corners) and
// doubled when the load factor passes 1/2.
class Welder {
 public:
  Welder(Mesh& mesh, std::size_t expected) : mesh_(mesh) { rehash(std::bit_ceil(std::max<std::size_t>(16, 2 * expected))); }

  VertexId add(const Vec3f& p) {
    if (2 * (mesh_.num_vertices() + 1) > slots_.size()) rehash(2 * slots_.size());
    const std::size_t mask = slots_.size() - 1;
    const auto k = key(p);
    std::size_t h = hash(k) & mask;
    const auto pos = mesh_.positions();
    while (true) {
      const std::uint32_t s = slots_[h];
      if (s == kEmpty) break;
      if (key(pos[s]) == k) return VertexId(s);
      h = (h + 1) & mask;
    }
    const VertexId v = mesh_.add_vertex(p);
    slots_[h] = v.value;
    return v;
  }

 private:
  static constexpr std::uint32_t kEmpty = 0xffffffffu;
  using Key = std::array<std::uint32_t, 3>;
  static Key key(const Vec3f& p) {
    return {std::bit_cast<std::uint32_t>(p.x), std::bit_cast<std::uint32_t>(p.y), std::bit_cast<std::uint32_t>(p.z)};
  }
  static std::size_t hash(const Key& k) {
    std::uint64_t h = (static_cast<std::uint64_t>(k[0]) << 32 | k[1]) * 0x9E3779B97F4A7C15ull;
    h ^= (h >> 29) ^ (static_cast<std::uint64_t>(k[2]) * 0xC2B2AE3D27D4EB4Full);
    h ^= h >> 32;
    h *= 0xD6E8FEB86659FD93ull;
    h ^= h >> 32;
    return static_cast<std::size_t>(h);
  }
  void rehash(std::size_t n) {
    slots_.assign(n, kEmpty);
    const std::size_t mask = n - 1;
    const auto pos = mesh_.positions();
    for (std::uint32_t v = 0; v < pos.size(); ++v) {
      std::size_t h = hash(key(pos[v])) & mask;
      while (slots_[h] != kEmpty) h = (h + 1) & mask;
      slots_[h] = v;
    }
  }
  Mesh& mesh_;
  std::vector<std::uint32_t> slots_;
};

Result<Mesh> read_binary(std::span<const std::uint8_t> b, std::string_view name) {
  if (b.size() < 84)
    return byte_error(ErrorCode::kTruncated, name, b.size(), "binary STL needs an 84-byte header");
  const std::uint64_t n = load_le<std::uint32_t>(b.data() + 80);
  if (84 + 50 * n > b.size())
    return byte_error(ErrorCode::kTruncated, name, 80,
                      fmt::format("header declares {} triangles ({} bytes) but the file has {} bytes", n,
                                  84 + 50 * n, b.size()));
  if (3 * n > kMaxCorners) return byte_error(ErrorCode::kLimit, name, 80, "too many triangles for a tessera Mesh");
  Mesh mesh;
  mesh.reserve_faces(n, 3 * n);
  mesh.reserve_vertices(n / 2 + 3);  // closed triangle meshes have about n/2 vertices
  Welder weld(mesh, n / 2 + 3);
  const std::uint8_t* p = b.data() + 84;
  for (std::uint64_t t = 0; t < n; ++t, p += 50) {
    VertexId v[3];
    for (int k = 0; k < 3; ++k) {
      const std::uint8_t* q = p + 12 + 12 * k;
      const Vec3f pos(load_le<float>(q), load_le<float>(q + 4), load_le<float>(q + 8));
      if (!is_finite(pos))
        return byte_error(ErrorCode::kInvalidInput, name, static_cast<std::uint64_t>(q - b.data()),
                          fmt::format("triangle {} has a non-finite vertex coordinate", t));
      v[k] = weld.add(pos);
    }
    mesh.add_triangle(v[0], v[1], v[2]);
  }
  return mesh;
}

// ascii: a keyword stream; line numbers come from positions.
Result<Mesh> read_ascii(std::span<const std::uint8_t> bytes, std::string_view name) {
  const char* const begin = reinterpret_cast<const char*>(bytes.data());
  const char* const end = begin + bytes.size();
  const char* p = begin;
  Mesh mesh;
  Welder weld(mesh, bytes.size() / 200);
  std::vector<VertexId> face;
  auto expect = [&](std::string_view kw) -> bool {
    p = skip_space(p, end);
    if (!token_is(p, end, kw)) return false;
    p += kw.size();
    return true;
  };
  auto err = [&](std::string_view what) {
    const char* at = skip_space(p, end);
    return text_error(at >= end ? ErrorCode::kTruncated : ErrorCode::kParse, name, begin, at,
                      fmt::format("expected {}, found {}", what, found(at, end)));
  };
  std::size_t solids = 0;
  for (;;) {
    p = skip_space(p, end);
    if (p == end && solids > 0) break;
    if (!expect("solid")) return err("'solid'");
    ++solids;
    p = skip_line(p, end);  // the solid's name
    for (;;) {
      p = skip_space(p, end);
      if (expect("endsolid")) {
        p = skip_line(p, end);
        break;
      }
      if (!expect("facet")) return err("'facet' or 'endsolid'");
      if (!expect("normal")) return err("'normal'");
      for (int k = 0; k < 3; ++k) {
        p = skip_space(p, end);
        float f;
        if (!parse_float(p, end, f) || !at_token_end(p, end)) return err("a normal component");
      }
      if (!expect("outer")) return err("'outer loop'");
      if (!expect("loop")) return err("'outer loop'");
      face.clear();
      while (!expect("endloop")) {
        if (!expect("vertex")) return err("'vertex' or 'endloop'");
        float xyz[3];
        for (float& x : xyz) {
          p = skip_space(p, end);
          const char* at = p;
          if (!parse_float(p, end, x) || !at_token_end(p, end)) return err("a vertex coordinate");
          if (!std::isfinite(x))
            return text_error(ErrorCode::kInvalidInput, name, begin, at, "vertex coordinate is not finite");
        }
        if (mesh.num_vertices() >= kMaxVertices || mesh.num_corners() + face.size() >= kMaxCorners)
          return text_error(ErrorCode::kLimit, name, begin, p, "too many vertices for a tessera Mesh");
        face.push_back(weld.add({xyz[0], xyz[1], xyz[2]}));
      }
      if (face.size() < 3)
        return text_error(ErrorCode::kInvalidInput, name, begin, p,
                          fmt::format("facet has {} vertices (expected at least 3)", face.size()));
      mesh.add_face(face);
      if (!expect("endfacet")) return err("'endfacet'");
    }
  }
  return mesh;
}

bool looks_like_text(std::span<const std::uint8_t> b) {
  const std::size_t n = std::min<std::size_t>(b.size(), 512);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint8_t c = b[i];
    if (!(c == '\n' || c == '\r' || c == '\t' || (c >= 0x20 && c < 0x7f))) return false;
  }
  return true;
}

Vec3f unit_normal(const Vec3f& a, const Vec3f& b, const Vec3f& c) {
  const Vec3d n = cross(Vec3d(b) - Vec3d(a), Vec3d(c) - Vec3d(a));
  const double l = norm(n);
  if (!(l > 0) || !std::isfinite(l)) return {0, 0, 0};
  return Vec3f(n / l);
}

}  // namespace

Result<Mesh> read_stl(std::span<const std::uint8_t> bytes, std::string_view name) {
  if (bytes.empty()) return make_error(ErrorCode::kParse, fmt::format("{}: empty file (expected an STL)", name));
  std::size_t i = 0;
  while (i < bytes.size() && i < 80 && is_space(static_cast<char>(bytes[i]))) ++i;
  const bool solid = bytes.size() - i >= 5 && std::memcmp(bytes.data() + i, "solid", 5) == 0;
  if (solid) {
    const bool size_matches =
        bytes.size() >= 84 && 84 + 50 * std::uint64_t{load_le<std::uint32_t>(bytes.data() + 80)} == bytes.size();
    if (size_matches && !looks_like_text(bytes)) return read_binary(bytes, name);
    return read_ascii(bytes, name);
  }
  return read_binary(bytes, name);
}

void write_stl(const Mesh& mesh, bool ascii, std::string& out) {
  std::uint64_t tris = 0;
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) tris += mesh.face_degree(FaceId(static_cast<std::uint32_t>(f))) - 2;
  const auto pos = mesh.positions();
  const auto fb = mesh.face_begin();
  const auto idx = mesh.indices();
  if (ascii) {
    TextOut o(out);
    o.reserve_more(64 + tris * 250);
    o.put("solid tessera\n");
    auto put3 = [&o](const Vec3f& v) {
      o.put_float(v.x);
      o.put(' ');
      o.put_float(v.y);
      o.put(' ');
      o.put_float(v.z);
      o.put('\n');
    };
    for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
      for (std::uint32_t k = fb[f] + 1; k + 1 < fb[f + 1]; ++k) {
        const Vec3f& a = pos[idx[fb[f]].value];
        const Vec3f& b = pos[idx[k].value];
        const Vec3f& c = pos[idx[k + 1].value];
        o.put("facet normal ");
        put3(unit_normal(a, b, c));
        o.put(" outer loop\n  vertex ");
        put3(a);
        o.put("  vertex ");
        put3(b);
        o.put("  vertex ");
        put3(c);
        o.put(" endloop\nendfacet\n");
      }
    }
    o.put("endsolid tessera\n");
    return;
  }
  std::string header = "binary STL written by tessera";
  header.resize(80, ' ');
  out += header;
  put_le(out, static_cast<std::uint32_t>(tris));
  const std::size_t start = out.size();
  out.resize(start + 50 * tris);
  char* w = out.data() + start;
  auto put = [&w](float v) {
    unsigned char b[4];
    std::memcpy(b, &v, 4);
    if constexpr (std::endian::native == std::endian::big) std::reverse(b, b + 4);
    std::memcpy(w, b, 4);
    w += 4;
  };
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    for (std::uint32_t k = fb[f] + 1; k + 1 < fb[f + 1]; ++k) {
      const Vec3f* v[3] = {&pos[idx[fb[f]].value], &pos[idx[k].value], &pos[idx[k + 1].value]};
      const Vec3f n = unit_normal(*v[0], *v[1], *v[2]);
      put(n.x), put(n.y), put(n.z);
      for (const Vec3f* q : v) put(q->x), put(q->y), put(q->z);
      *w++ = 0;
      *w++ = 0;
    }
  }
}

}  // namespace tessera::io::detail
