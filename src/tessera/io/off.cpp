// Object File Format (OFF) reader and writer.
//
// Follows the Geomview OFF description (Geomview manual, "OFF files", Phillips/Levy/Munzner 1993): an optional
// `[ST][C][N]OFF` keyword, then `NV NF [NE]`, NV vertex lines and NF face lines `n i1 .. in [colour]`, with '#'
// comments anywhere. The counts may sit on the keyword's line or the next one; the edge count is optional.
// Vertex lines are read as three coordinates and the rest of the line (normal, colour, texture coordinates of
// the NOFF / COFF / STOFF variants) is skipped, which handles colour with 3 or 4 components without guessing;
// trailing values on a face line (its colour) are ignored too. Departures: the 4D (4OFF), nOFF and BINARY
// variants are reported as unsupported. Header counts are checked against the bytes that follow (a vertex line
// needs >= 6 bytes, a face line >= 8) before anything is reserved.
#include <vector>

#include "tessera/io/detail/formats.h"
#include "tessera/io/detail/parse_util.h"

namespace tessera::io::detail {
namespace {

// Skips whitespace (including newlines) and '#' comments.
const char* skip_space_comments(const char* p, const char* end) {
  for (;;) {
    p = skip_space(p, end);
    if (p < end && *p == '#') {
      p = skip_line(p, end);
      continue;
    }
    return p;
  }
}
// Skips horizontal whitespace and a trailing comment; true when p is then at a line end (or end of input).
bool rest_of_line_empty(const char*& p, const char* end) {
  p = skip_hspace(p, end);
  if (p < end && *p == '#') {
    p = skip_line(p, end) - 1;
    if (p < end && *p != '\n') p = end;
  }
  return p == end || *p == '\n';
}

}  // namespace

Result<Mesh> read_off(std::span<const std::uint8_t> bytes, std::string_view name) {
  const char* const begin = reinterpret_cast<const char*>(bytes.data());
  const char* const end = begin + bytes.size();
  if (bytes.empty()) return make_error(ErrorCode::kParse, fmt::format("{}: empty file (expected 'OFF')", name));
  const char* p = begin;
  if (bytes.size() >= 3 && std::memcmp(p, "\xEF\xBB\xBF", 3) == 0) p += 3;

  // --- keyword ---
  p = skip_space_comments(p, end);
  const char* kw = p;
  while (p < end && !is_space(*p) && *p != '#') ++p;
  const std::string_view key(kw, static_cast<std::size_t>(p - kw));
  if (key.size() < 3 || key.substr(key.size() - 3) != "OFF")
    return text_error(ErrorCode::kParse, name, begin, kw,
                      fmt::format("expected an OFF keyword (OFF, COFF, NOFF, ...), found {}", found(kw, end)));
  const std::string_view prefix = key.substr(0, key.size() - 3);
  for (char c : prefix) {
    if (c == '4' || c == 'n')
      return text_error(ErrorCode::kUnsupported, name, begin, kw,
                        fmt::format("the {} variant (not 3D) is not supported", key));
    if (c != 'S' && c != 'T' && c != 'C' && c != 'N')
      return text_error(ErrorCode::kParse, name, begin, kw,
                        fmt::format("expected an OFF keyword (OFF, COFF, NOFF, ...), found {}", found(kw, end)));
  }
  {
    const char* q = skip_hspace(p, end);
    if (token_is(q, end, "BINARY"))
      return text_error(ErrorCode::kUnsupported, name, begin, q, "binary OFF is not supported");
  }

  // --- counts: NV NF [NE] ---
  std::uint64_t counts[2] = {0, 0};
  for (std::uint64_t& c : counts) {
    p = skip_space_comments(p, end);
    const char* at = p;
    if (!parse_uint(p, end, c) || !at_token_end(p, end, true))
      return text_error(p >= end ? ErrorCode::kTruncated : ErrorCode::kParse, name, begin, at,
                        fmt::format("expected the vertex and face counts 'NV NF [NE]', found {}", found(at, end)));
  }
  const char* counts_pos = p;
  if (!rest_of_line_empty(p, end)) {  // optional edge count, on the same line
    const char* at = p;
    std::uint64_t ne = 0;
    if (!parse_uint(p, end, ne) || !rest_of_line_empty(p, end))
      return text_error(ErrorCode::kParse, name, begin, at,
                        fmt::format("expected an edge count or the end of the line, found {}", found(at, end)));
  }
  const std::uint64_t nv = counts[0], nf = counts[1];
  const auto remaining = static_cast<std::uint64_t>(end - p);
  if (nv > kMaxVertices || nf > kMaxCorners / 3 ||
      (nv > remaining || nf > remaining || 6 * nv + 8 * nf > remaining + 1))
    return text_error(ErrorCode::kTruncated, name, begin, counts_pos,
                      fmt::format("header declares {} vertices and {} faces but only {} bytes follow", nv, nf,
                                  remaining));

  Mesh mesh;
  mesh.reserve_vertices(nv);
  mesh.reserve_faces(nf, 3 * nf);
  for (std::uint64_t i = 0; i < nv; ++i) {
    float xyz[3];
    for (float& x : xyz) {
      p = skip_space_comments(p, end);
      const char* at = p;
      if (!parse_float(p, end, x) || !at_token_end(p, end, true))
        return text_error(p >= end ? ErrorCode::kTruncated : ErrorCode::kParse, name, begin, at,
                          fmt::format("expected 3 coordinates of vertex {} (of {}), found {}", i, nv, found(at, end)));
      if (!std::isfinite(x))
        return text_error(ErrorCode::kInvalidInput, name, begin, at,
                          fmt::format("vertex {} has a non-finite coordinate", i));
    }
    mesh.add_vertex({xyz[0], xyz[1], xyz[2]});
    p = skip_line(p, end);
  }
  std::vector<VertexId> face;
  for (std::uint64_t i = 0; i < nf; ++i) {
    p = skip_space_comments(p, end);
    const char* at = p;
    std::uint64_t n = 0;
    if (!parse_uint(p, end, n) || !at_token_end(p, end, true))
      return text_error(p >= end ? ErrorCode::kTruncated : ErrorCode::kParse, name, begin, at,
                        fmt::format("expected the vertex count of face {} (of {}), found {}", i, nf, found(at, end)));
    if (n < 3)
      return text_error(ErrorCode::kInvalidInput, name, begin, at,
                        fmt::format("face {} has {} vertices (expected at least 3)", i, n));
    if (n > static_cast<std::uint64_t>(end - p) / 2 + 1)
      return text_error(ErrorCode::kTruncated, name, begin, at,
                        fmt::format("face {} declares {} vertices but the file ends first", i, n));
    if (mesh.num_corners() + n > kMaxCorners)
      return text_error(ErrorCode::kLimit, name, begin, at, "too many face corners for a tessera Mesh");
    face.clear();
    for (std::uint64_t k = 0; k < n; ++k) {
      p = skip_space_comments(p, end);
      const char* ip = p;
      std::uint64_t v = 0;
      if (!parse_uint(p, end, v) || !at_token_end(p, end, true))
        return text_error(p >= end ? ErrorCode::kTruncated : ErrorCode::kParse, name, begin, ip,
                          fmt::format("expected {} vertex indices for face {}, found {}", n, i, found(ip, end)));
      if (v >= nv)
        return text_error(ErrorCode::kInvalidInput, name, begin, ip,
                          fmt::format("face {}: vertex index {} out of range ({} vertices)", i, v, nv));
      face.push_back(VertexId(static_cast<std::uint32_t>(v)));
    }
    mesh.add_face(face);
    p = skip_line(p, end);  // optional face colour
  }
  return mesh;
}

void write_off(const Mesh& mesh, std::string& out) {
  TextOut o(out);
  o.reserve_more(64 + mesh.num_vertices() * 34 + mesh.num_corners() * 8 + mesh.num_faces() * 3);
  o.put(fmt::format("OFF\n{} {} 0\n", mesh.num_vertices(), mesh.num_faces()));
  for (const Vec3f& v : mesh.positions()) {
    o.put_float(v.x);
    o.put(' ');
    o.put_float(v.y);
    o.put(' ');
    o.put_float(v.z);
    o.put('\n');
  }
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    const auto fv = mesh.face(FaceId(static_cast<std::uint32_t>(f)));
    o.put_uint(fv.size());
    for (VertexId v : fv) {
      o.put(' ');
      o.put_uint(v.value);
    }
    o.put('\n');
  }
}

}  // namespace tessera::io::detail
