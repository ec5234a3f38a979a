// Wavefront OBJ reader and writer (geometry subset: `v` and `f`).
//
// Follows the OBJ statement syntax of the Wavefront "Advanced Visualizer" appendix B1 (1992): one statement per
// line, `v x y z [w]`, `f v1 v2 v3 ...` where each corner is `v`, `v/vt`, `v//vn` or `v/vt/vn`, 1-based indices
// and negative indices relative to the vertices read so far. Departures: texture/normal indices are checked for
// syntax but dropped; vt/vn/vp, grouping (g, o, s), materials (usemtl, mtllib), lines/points (l, p) and the
// free-form statements are ignored; unknown statements are errors (so a non-OBJ file is not read as an empty
// mesh). Positive indices may refer forward; they are checked once the whole file has been read.
// The reader is a single pass over the buffer with std::from_chars; no iostreams, no per-line allocation.
#include <array>
#include <string_view>
#include <vector>

#include "tessera/io/detail/formats.h"
#include "tessera/io/detail/parse_util.h"

namespace tessera::io::detail {
namespace {

bool is_ignored_statement(std::string_view k) {
  static constexpr std::array<std::string_view, 37> kIgnored = {
      "vt",   "vn",    "vp",       "g",        "o",        "s",      "usemtl",    "mtllib",    "l",
      "p",    "cstype", "deg",     "bmat",     "step",     "curv",   "curv2",     "surf",      "parm",
      "trim", "hole",  "scrv",     "sp",       "end",      "con",    "mg",        "bevel",     "c_interp",
      "d_interp", "lod", "maplib", "usemap",   "shadow_obj", "trace_obj", "ctech", "stech",   "call",
      "csh"};
  for (std::string_view s : kIgnored)
    if (s == k) return true;
  return false;
}

// Skips an optional signed integer (the vt / vn slot of a corner). Returns false on a malformed slot.
bool skip_optional_int(const char*& p, const char* end) {
  if (p < end && (*p == '-' || *p == '+')) {
    ++p;
    if (p == end || *p < '0' || *p > '9') return false;
  }
  while (p < end && *p >= '0' && *p <= '9') ++p;
  return true;
}

}  // namespace

Result<Mesh> read_obj(std::span<const std::uint8_t> bytes, std::string_view name) {
  const char* const begin = reinterpret_cast<const char*>(bytes.data());
  const char* const end = begin + bytes.size();
  if (bytes.empty()) return make_error(ErrorCode::kParse, fmt::format("{}: empty file (expected OBJ statements)", name));
  const char* p = begin;
  if (bytes.size() >= 3 && std::memcmp(p, "\xEF\xBB\xBF", 3) == 0) p += 3;  // UTF-8 byte order mark

  Mesh mesh;
  {
    // Pre-pass (memchr over line ends) counting `v ` and `f ` lines, so the arrays are allocated once. The counts
    // are bounded by the file size, so this never over-allocates from untrusted data.
    std::size_t nv = 0, nf = 0;
    for (const char* q = p; q < end;) {
      if (end - q > 1 && is_hspace(q[1])) {
        nv += q[0] == 'v';
        nf += q[0] == 'f';
      }
      q = skip_line(q, end);
    }
    mesh.reserve_vertices(nv);
    mesh.reserve_faces(nf, 3 * nf);
  }
  std::vector<VertexId> face;
  face.reserve(16);
  std::uint64_t forward_max = 0;  // largest positive index that referred past the vertices read so far (+1)
  const char* forward_pos = nullptr;

  while (p < end) {
    p = skip_hspace(p, end);
    if (p == end) break;
    const char c = *p;
    if (c == '\n') {
      ++p;
      continue;
    }
    if (c == '#') {
      p = skip_line(p, end);
      continue;
    }
    const char* kw = p;
    while (p < end && !is_space(*p)) ++p;
    const std::string_view key(kw, static_cast<std::size_t>(p - kw));

    if (key == "v") {
      if (mesh.num_vertices() >= kMaxVertices)
        return text_error(ErrorCode::kLimit, name, begin, kw, "too many vertices for a tessera Mesh");
      float xyz[3];
      for (float& x : xyz) {
        p = skip_hspace(p, end);
        const char* at = p;
        if (!parse_float(p, end, x) || !at_token_end(p, end, true))
          return text_error(ErrorCode::kParse, name, begin, at,
                            fmt::format("expected 3 vertex coordinates after 'v', found {}", found(at, end)));
        if (!std::isfinite(x))
          return text_error(ErrorCode::kInvalidInput, name, begin, at, "vertex coordinate is not finite");
      }
      mesh.add_vertex({xyz[0], xyz[1], xyz[2]});
      p = skip_line(p, end);  // optional w or per-vertex colour values
    } else if (key == "f") {
      face.clear();
      const std::uint64_t nv = mesh.num_vertices();
      for (;;) {
        p = skip_hspace(p, end);
        if (p == end || *p == '\n' || *p == '#') break;
        const char* at = p;
        std::int64_t idx = 0;
        if (!parse_int(p, end, idx))
          return text_error(ErrorCode::kParse, name, begin, at,
                            fmt::format("expected a vertex index, found {}", found(at, end)));
        if (p < end && *p == '/') {
          ++p;
          if (!skip_optional_int(p, end))
            return text_error(ErrorCode::kParse, name, begin, at, "malformed texture index in face corner");
          if (p < end && *p == '/') {
            ++p;
            if (!skip_optional_int(p, end))
              return text_error(ErrorCode::kParse, name, begin, at, "malformed normal index in face corner");
          }
        }
        if (!at_token_end(p, end, true))
          return text_error(ErrorCode::kParse, name, begin, at,
                            fmt::format("expected a face corner v, v/vt, v//vn or v/vt/vn, found {}",
                                        found(at, end)));
        std::uint64_t v = 0;
        if (idx > 0) {
          v = static_cast<std::uint64_t>(idx - 1);
          if (v >= kMaxVertices)
            return text_error(ErrorCode::kInvalidInput, name, begin, at,
                              fmt::format("vertex index {} out of range", idx));
          if (v >= nv && v + 1 > forward_max) {
            forward_max = v + 1;
            forward_pos = at;
          }
        } else if (idx < 0) {
          if (static_cast<std::uint64_t>(-(idx + 1)) >= nv)  // -(idx+1) avoids overflow at INT64_MIN
            return text_error(ErrorCode::kInvalidInput, name, begin, at,
                              fmt::format("relative vertex index {} out of range ({} vertices so far)", idx, nv));
          v = nv - static_cast<std::uint64_t>(-(idx + 1)) - 1;
        } else {
          return text_error(ErrorCode::kInvalidInput, name, begin, at, "vertex index 0 (OBJ indices start at 1)");
        }
        face.push_back(VertexId(static_cast<std::uint32_t>(v)));
      }
      if (face.size() < 3)
        return text_error(ErrorCode::kInvalidInput, name, begin, kw,
                          fmt::format("face has {} vertices (expected at least 3)", face.size()));
      if (mesh.num_corners() + face.size() > kMaxCorners)
        return text_error(ErrorCode::kLimit, name, begin, kw, "too many face corners for a tessera Mesh");
      mesh.add_face(face);
      p = skip_line(p, end);
    } else if (is_ignored_statement(key)) {
      p = skip_line(p, end);
    } else {
      return text_error(ErrorCode::kParse, name, begin, kw,
                        fmt::format("expected an OBJ statement (v, f, vt, vn, g, o, ...), found {}",
                                    found(kw, end)));
    }
  }
  if (forward_max > mesh.num_vertices())
    return text_error(ErrorCode::kInvalidInput, name, begin, forward_pos,
                      fmt::format("vertex index {} out of range (the file has {} vertices)", forward_max,
                                  mesh.num_vertices()));
  return mesh;
}

void write_obj(const Mesh& mesh, std::string& out) {
  TextOut o(out);
  o.reserve_more(64 + mesh.num_vertices() * 36 + mesh.num_corners() * 9 + mesh.num_faces() * 3);
  o.put(fmt::format("# tessera OBJ: {} vertices, {} faces\n", mesh.num_vertices(), mesh.num_faces()));
  for (const Vec3f& v : mesh.positions()) {
    o.put("v ");
    o.put_float(v.x);
    o.put(' ');
    o.put_float(v.y);
    o.put(' ');
    o.put_float(v.z);
    o.put('\n');
  }
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    o.put('f');
    for (VertexId v : mesh.face(FaceId(static_cast<std::uint32_t>(f)))) {
      o.put(' ');
      o.put_uint(std::uint64_t{v.value} + 1);
    }
    o.put('\n');
  }
}

}  // namespace tessera::io::detail
