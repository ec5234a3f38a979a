// Stanford PLY reader and writer.
//
// Follows Greg Turk's PLY description (Turk, "The PLY Polygon File Format", 1994): an ascii header of
// `element NAME COUNT` blocks, each with `property TYPE NAME` or `property list COUNT_TYPE ITEM_TYPE NAME`
// lines, then the body in ascii, binary_little_endian or binary_big_endian. The reader accepts any property
// order and any scalar type (char..double, and the int8..float64 aliases) and skips every element and property
// it does not use; it takes x/y/z (and optional red/green/blue and quality) from `vertex` and the
// vertex_indices (or vertex_index) list from `face`. Departures: list properties on vertices and all other
// elements are skipped; colours of a float type are scaled by 255. Before anything is allocated from a header
// count, the count is checked against the bytes left (binary: count * smallest record size; ascii: two bytes
// per record). The writer emits binary little-endian (or ascii) with float x y z, optional float quality and
// uchar red green blue, and a `list uchar int vertex_indices` face list (uint/uint when needed).
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "tessera/io/detail/formats.h"
#include "tessera/io/detail/parse_util.h"

namespace tessera::io::detail {
namespace {

enum class PlyType : std::uint8_t { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

std::size_t type_size(PlyType t) {
  switch (t) {
    case PlyType::kInt8: case PlyType::kUint8: return 1;
    case PlyType::kInt16: case PlyType::kUint16: return 2;
    case PlyType::kInt32: case PlyType::kUint32: case PlyType::kFloat32: return 4;
    case PlyType::kFloat64: return 8;
  }
  return 1;
}
bool is_float_type(PlyType t) { return t == PlyType::kFloat32 || t == PlyType::kFloat64; }

std::optional<PlyType> parse_type(std::string_view s) {
  if (s == "char" || s == "int8") return PlyType::kInt8;
  if (s == "uchar" || s == "uint8") return PlyType::kUint8;
  if (s == "short" || s == "int16") return PlyType::kInt16;
  if (s == "ushort" || s == "uint16") return PlyType::kUint16;
  if (s == "int" || s == "int32") return PlyType::kInt32;
  if (s == "uint" || s == "uint32") return PlyType::kUint32;
  if (s == "float" || s == "float32") return PlyType::kFloat32;
  if (s == "double" || s == "float64") return PlyType::kFloat64;
  return std::nullopt;
}

enum class Role : std::uint8_t { kOther, kX, kY, kZ, kRed, kGreen, kBlue, kQuality, kIndices };

struct Property {
  std::string name;
  bool is_list = false;
  PlyType type = PlyType::kFloat32;        // item type
  PlyType count_type = PlyType::kUint8;    // lists only
  Role role = Role::kOther;
};

struct Element {
  std::string name;
  std::uint64_t count = 0;
  std::vector<Property> props;
  const char* header_pos = nullptr;
  std::size_t min_record_bytes() const {
    std::size_t s = 0;
    for (const Property& p : props) s += type_size(p.is_list ? p.count_type : p.type);
    return s;
  }
};

enum class Encoding { kAscii, kLittle, kBig };

// --- body sources: one value at a time, bounds-checked ---------------------------------------------------------

class BinarySource {
 public:
  BinarySource(const std::uint8_t* begin, const std::uint8_t* p, const std::uint8_t* end, bool big,
               std::string_view name)
      : begin_(begin), p_(p), end_(end), big_(big), name_(name) {}

  std::size_t remaining() const { return static_cast<std::size_t>(end_ - p_); }

  // Reads a scalar of type t as double (exact for every PLY type). False when the input ends.
  bool read(PlyType t, double& out) {
    const std::size_t n = type_size(t);
    if (remaining() < n) return false;
    switch (t) {
      case PlyType::kInt8: out = static_cast<std::int8_t>(*p_); break;
      case PlyType::kUint8: out = *p_; break;
      case PlyType::kInt16: out = big_ ? load_be<std::int16_t>(p_) : load_le<std::int16_t>(p_); break;
      case PlyType::kUint16: out = big_ ? load_be<std::uint16_t>(p_) : load_le<std::uint16_t>(p_); break;
      case PlyType::kInt32: out = big_ ? load_be<std::int32_t>(p_) : load_le<std::int32_t>(p_); break;
      case PlyType::kUint32: out = big_ ? load_be<std::uint32_t>(p_) : load_le<std::uint32_t>(p_); break;
      case PlyType::kFloat32: out = big_ ? load_be<float>(p_) : load_le<float>(p_); break;
      case PlyType::kFloat64: out = big_ ? load_be<double>(p_) : load_le<double>(p_); break;
    }
    p_ += n;
    return true;
  }
  bool skip(PlyType t, std::uint64_t count) {
    const std::uint64_t n = type_size(t) * count;  // count <= 2^32, no overflow
    if (remaining() < n) return false;
    p_ += n;
    return true;
  }
  // Floats are read in their own type so x/y/z keep every bit.
  bool read_float(PlyType t, float& out) {
    if (t == PlyType::kFloat32) {
      if (remaining() < 4) return false;
      out = big_ ? load_be<float>(p_) : load_le<float>(p_);
      p_ += 4;
      return true;
    }
    double d = 0;
    if (!read(t, d)) return false;
    out = static_cast<float>(d);
    return true;
  }
  // Integer read for counts and indices: integral types only, as int64.
  bool read_int(PlyType t, std::int64_t& out, bool& not_integral) {
    double d = 0;
    if (!read(t, d)) return false;
    if (is_float_type(t)) {
      not_integral = !(d == std::floor(d)) || !(std::fabs(d) < 9.0e15);
      if (not_integral) return true;
    }
    out = static_cast<std::int64_t>(d);
    return true;
  }
  Error error(ErrorCode code, std::string_view msg) const {
    return byte_error(code, name_, static_cast<std::uint64_t>(p_ - begin_), msg);
  }
  Error eof_error(std::string_view what) const {
    return error(ErrorCode::kTruncated, fmt::format("file ends inside {}", what));
  }
  std::uint64_t offset() const { return static_cast<std::uint64_t>(p_ - begin_); }

 private:
  const std::uint8_t* begin_;
  const std::uint8_t* p_;
  const std::uint8_t* end_;
  bool big_;
  std::string_view name_;
};

class AsciiSource {
 public:
  AsciiSource(const char* begin, const char* p, const char* end, std::string_view name)
      : begin_(begin), p_(p), at_(p), end_(end), name_(name) {}

  std::size_t remaining() const { return static_cast<std::size_t>(end_ - p_); }

  bool read(PlyType t, double& out) {
    p_ = skip_space(p_, end_);
    at_ = p_;
    expected_ = is_float_type(t) ? "a number" : "an integer";
    if (is_float_type(t)) {
      if (!parse_double(p_, end_, out) || !at_token_end(p_, end_)) return fail();
      return true;
    }
    std::int64_t v;
    if (!parse_int(p_, end_, v) || !at_token_end(p_, end_)) return fail();
    out = static_cast<double>(v);
    return true;
  }
  bool skip(PlyType, std::uint64_t count) {
    for (std::uint64_t i = 0; i < count; ++i) {
      p_ = skip_space(p_, end_);
      at_ = p_;
      if (p_ == end_) return fail();
      while (p_ < end_ && !is_space(*p_)) ++p_;
    }
    return true;
  }
  bool read_float(PlyType t, float& out) {
    p_ = skip_space(p_, end_);
    at_ = p_;
    expected_ = "a number";
    if (t == PlyType::kFloat32) {
      if (!parse_float(p_, end_, out) || !at_token_end(p_, end_)) return fail();
      return true;
    }
    double d = 0;
    if (!read(t, d)) return false;
    out = static_cast<float>(d);
    return true;
  }
  bool read_int(PlyType t, std::int64_t& out, bool& not_integral) {
    p_ = skip_space(p_, end_);
    at_ = p_;
    expected_ = "an integer";
    if (is_float_type(t)) {
      double d = 0;
      if (!read(t, d)) return false;
      not_integral = !(d == std::floor(d)) || !(std::fabs(d) < 9.0e15);
      out = not_integral ? 0 : static_cast<std::int64_t>(d);
      return true;
    }
    if (!parse_int(p_, end_, out) || !at_token_end(p_, end_)) return fail();
    return true;
  }
  Error error(ErrorCode code, std::string_view msg) const { return text_error(code, name_, begin_, at_, msg); }
  Error eof_error(std::string_view what) const {
    if (at_ >= end_) return error(ErrorCode::kTruncated, fmt::format("file ends inside {}", what));
    return error(ErrorCode::kParse, fmt::format("expected {} in {}, found {}", expected_, what, found(at_, end_)));
  }
  std::uint64_t offset() const { return static_cast<std::uint64_t>(p_ - begin_); }

 private:
  bool fail() { return false; }
  const char* begin_;
  const char* p_;
  const char* at_ = nullptr;
  const char* end_;
  const char* expected_ = "a number";
  std::string_view name_;
};

std::uint8_t to_color(PlyType t, double v) {
  if (is_float_type(t)) v *= 255.0;
  if (!(v > 0)) return 0;
  if (v >= 255) return 255;
  return static_cast<std::uint8_t>(v + (is_float_type(t) ? 0.5 : 0.0));
}

template <class Src>
Status read_vertices(Src& src, const Element& el, Mesh& mesh, bool colors, bool quality) {
  const std::string what = "vertex element";
  mesh.reserve_vertices(el.count);
  if (colors) mesh.vertex_colors().resize(el.count);
  if (quality) mesh.vertex_quality().resize(el.count);
  for (std::uint64_t i = 0; i < el.count; ++i) {
    Vec3f pos;
    std::array<std::uint8_t, 3> rgb{0, 0, 0};
    float q = 0;
    for (const Property& pr : el.props) {
      if (pr.is_list) {
        bool bad = false;
        std::int64_t n = 0;
        if (!src.read_int(pr.count_type, n, bad)) return src.eof_error(what);
        if (bad || n < 0) return src.error(ErrorCode::kParse, "invalid list count");
        if (!src.skip(pr.type, static_cast<std::uint64_t>(n))) return src.eof_error(what);
        continue;
      }
      switch (pr.role) {
        case Role::kX:
        case Role::kY:
        case Role::kZ: {
          float f;
          if (!src.read_float(pr.type, f)) return src.eof_error(what);
          if (!std::isfinite(f))
            return src.error(ErrorCode::kInvalidInput, fmt::format("vertex {} has a non-finite coordinate", i));
          (pr.role == Role::kX ? pos.x : pr.role == Role::kY ? pos.y : pos.z) = f;
          break;
        }
        case Role::kRed:
        case Role::kGreen:
        case Role::kBlue: {
          double d = 0;
          if (!src.read(pr.type, d)) return src.eof_error(what);
          rgb[pr.role == Role::kRed ? 0 : pr.role == Role::kGreen ? 1 : 2] = to_color(pr.type, d);
          break;
        }
        case Role::kQuality: {
          double d = 0;
          if (!src.read(pr.type, d)) return src.eof_error(what);
          q = static_cast<float>(d);
          break;
        }
        default:
          if (!src.skip(pr.type, 1)) return src.eof_error(what);
      }
    }
    mesh.add_vertex(pos);
    if (colors) mesh.vertex_colors()[i] = rgb;
    if (quality) mesh.vertex_quality()[i] = q;
  }
  return {};
}

template <class Src>
Status read_faces(Src& src, const Element& el, std::uint64_t num_vertices, Mesh& mesh) {
  const std::string what = "face element";
  mesh.reserve_faces(el.count, 3 * el.count);
  std::vector<VertexId> face;
  for (std::uint64_t i = 0; i < el.count; ++i) {
    bool have = false;
    for (const Property& pr : el.props) {
      if (!pr.is_list) {
        if (!src.skip(pr.type, 1)) return src.eof_error(what);
        continue;
      }
      bool bad = false;
      std::int64_t n = 0;
      if (!src.read_int(pr.count_type, n, bad)) return src.eof_error(what);
      if (bad || n < 0) return src.error(ErrorCode::kParse, fmt::format("face {}: invalid list count", i));
      const auto count = static_cast<std::uint64_t>(n);
      if (pr.role != Role::kIndices || have) {
        if (!src.skip(pr.type, count)) return src.eof_error(what);
        continue;
      }
      have = true;
      if (count < 3)
        return src.error(ErrorCode::kInvalidInput,
                         fmt::format("face {} has {} vertices (expected at least 3)", i, count));
      if (count > src.remaining()) return src.eof_error(what);
      if (mesh.num_corners() + count > kMaxCorners)
        return src.error(ErrorCode::kLimit, "too many face corners for a tessera Mesh");
      face.clear();
      for (std::uint64_t k = 0; k < count; ++k) {
        std::int64_t v = 0;
        if (!src.read_int(pr.type, v, bad)) return src.eof_error(what);
        if (bad || v < 0 || static_cast<std::uint64_t>(v) >= num_vertices)
          return src.error(ErrorCode::kInvalidInput,
                           fmt::format("face {}: vertex index {} out of range ({} vertices)", i, v, num_vertices));
        face.push_back(VertexId(static_cast<std::uint32_t>(v)));
      }
      mesh.add_face(face);
    }
  }
  return {};
}

template <class Src>
Status skip_element(Src& src, const Element& el) {
  const std::string what = "element '" + el.name + "'";
  for (std::uint64_t i = 0; i < el.count; ++i) {
    for (const Property& pr : el.props) {
      if (pr.is_list) {
        bool bad = false;
        std::int64_t n = 0;
        if (!src.read_int(pr.count_type, n, bad)) return src.eof_error(what);
        if (bad || n < 0) return src.error(ErrorCode::kParse, "invalid list count");
        if (!src.skip(pr.type, static_cast<std::uint64_t>(n))) return src.eof_error(what);
      } else if (!src.skip(pr.type, 1)) {
        return src.eof_error(what);
      }
    }
  }
  return {};
}

template <class Src>
Result<Mesh> read_body(Src& src, const std::vector<Element>& elements, bool ascii, std::string_view name,
                       const char* begin) {
  Mesh mesh;
  std::uint64_t nv = 0;
  bool colors = false, quality = false;
  for (const Element& el : elements) {
    if (el.name != "vertex") continue;
    nv = el.count;
    int rgb = 0;
    for (const Property& p : el.props) {
      if (p.role == Role::kRed || p.role == Role::kGreen || p.role == Role::kBlue) ++rgb;
      if (p.role == Role::kQuality) quality = true;
    }
    colors = rgb == 3;
  }
  for (const Element& el : elements) {
    if (el.count == 0 || el.props.empty()) continue;
    // Never allocate from an unchecked count: every record needs at least this many bytes.
    const std::uint64_t min_bytes = ascii ? 2 * el.props.size() - 1 : el.min_record_bytes();
    if (el.count > (src.remaining() + 1) / min_bytes)
      return text_error(ErrorCode::kTruncated, name, begin, el.header_pos,
                        fmt::format("element '{}' declares {} records but only {} bytes follow", el.name,
                                    el.count, src.remaining()));
    Status st;
    if (el.name == "vertex") st = read_vertices(src, el, mesh, colors, quality);
    else if (el.name == "face") st = read_faces(src, el, nv, mesh);
    else st = skip_element(src, el);
    if (!st.ok()) return st.take_error();
  }
  return mesh;
}

}  // namespace

Result<Mesh> read_ply(std::span<const std::uint8_t> bytes, std::string_view name) {
  const char* const begin = reinterpret_cast<const char*>(bytes.data());
  const char* const end = begin + bytes.size();
  if (bytes.empty()) return make_error(ErrorCode::kParse, fmt::format("{}: empty file (expected 'ply')", name));

  // --- header: line by line ---
  const char* p = begin;
  auto next_line = [&](std::string_view& line) -> bool {
    if (p >= end) return false;
    const char* e = static_cast<const char*>(std::memchr(p, '\n', static_cast<std::size_t>(end - p)));
    const char* le = e ? e : end;
    line = std::string_view(p, static_cast<std::size_t>(le - p));
    while (!line.empty() && (line.back() == '\r')) line.remove_suffix(1);
    p = e ? e + 1 : end;
    return true;
  };
  auto split = [](std::string_view line, std::array<std::string_view, 6>& tok) -> std::size_t {
    std::size_t n = 0, i = 0;
    while (i < line.size() && n < tok.size()) {
      while (i < line.size() && is_hspace(line[i])) ++i;
      if (i == line.size()) break;
      const std::size_t s = i;
      while (i < line.size() && !is_hspace(line[i])) ++i;
      tok[n++] = line.substr(s, i - s);
    }
    while (i < line.size() && is_hspace(line[i])) ++i;
    return i < line.size() ? tok.size() + 1 : n;  // more tokens than fit: report as too many
  };

  std::string_view line;
  std::array<std::string_view, 6> tok;
  const char* line_pos = p;
  if (!next_line(line) || split(line, tok) != 1 || tok[0] != "ply")
    return text_error(ErrorCode::kParse, name, begin, begin, "expected 'ply' on the first line");

  std::optional<Encoding> enc;
  std::vector<Element> elements;
  bool ended = false;
  while (true) {
    line_pos = p;
    if (!next_line(line)) break;
    const std::size_t n = split(line, tok);
    if (n == 0) continue;
    const std::string_view kw = tok[0];
    if (kw == "end_header") {
      ended = true;
      break;
    }
    if (kw == "comment" || kw == "obj_info") continue;
    if (kw == "format") {
      if (n != 3 || enc)
        return text_error(ErrorCode::kParse, name, begin, line_pos, "expected 'format ENCODING 1.0' once");
      if (tok[1] == "ascii") enc = Encoding::kAscii;
      else if (tok[1] == "binary_little_endian") enc = Encoding::kLittle;
      else if (tok[1] == "binary_big_endian") enc = Encoding::kBig;
      else
        return text_error(ErrorCode::kParse, name, begin, line_pos,
                          "expected format ascii, binary_little_endian or binary_big_endian");
      if (tok[2] != "1.0" && tok[2] != "1")
        return text_error(ErrorCode::kUnsupported, name, begin, line_pos, "unsupported PLY version (expected 1.0)");
      continue;
    }
    if (kw == "element") {
      std::uint64_t count = 0;
      const char* cp = tok[2].data();
      if (n != 3 || !parse_uint(cp, tok[2].data() + tok[2].size(), count) || cp != tok[2].data() + tok[2].size())
        return text_error(ErrorCode::kParse, name, begin, line_pos, "expected 'element NAME COUNT'");
      for (const Element& e : elements)
        if (e.name == tok[1])
          return text_error(ErrorCode::kParse, name, begin, line_pos,
                            fmt::format("duplicate element '{}'", tok[1]));
      Element e;
      e.name = std::string(tok[1]);
      e.count = count;
      e.header_pos = line_pos;
      elements.push_back(std::move(e));
      continue;
    }
    if (kw == "property") {
      if (elements.empty())
        return text_error(ErrorCode::kParse, name, begin, line_pos, "property before any element");
      Property pr;
      if (n == 5 && tok[1] == "list") {
        auto ct = parse_type(tok[2]), it = parse_type(tok[3]);
        if (!ct || !it)
          return text_error(ErrorCode::kParse, name, begin, line_pos, "expected a PLY scalar type in property list");
        if (is_float_type(*ct))
          return text_error(ErrorCode::kParse, name, begin, line_pos, "list count type must be an integer type");
        pr.is_list = true;
        pr.count_type = *ct;
        pr.type = *it;
        pr.name = std::string(tok[4]);
      } else if (n == 3) {
        auto t = parse_type(tok[1]);
        if (!t)
          return text_error(ErrorCode::kParse, name, begin, line_pos,
                            fmt::format("expected a PLY scalar type, found '{}'", tok[1]));
        pr.type = *t;
        pr.name = std::string(tok[2]);
      } else {
        return text_error(ErrorCode::kParse, name, begin, line_pos,
                          "expected 'property TYPE NAME' or 'property list COUNT_TYPE ITEM_TYPE NAME'");
      }
      Element& el = elements.back();
      for (const Property& q : el.props)
        if (q.name == pr.name)
          return text_error(ErrorCode::kParse, name, begin, line_pos,
                            fmt::format("duplicate property '{}'", pr.name));
      if (el.name == "vertex") {
        const Role r = pr.name == "x" ? Role::kX : pr.name == "y" ? Role::kY : pr.name == "z" ? Role::kZ
                     : (pr.name == "red" || pr.name == "r") ? Role::kRed
                     : (pr.name == "green" || pr.name == "g") ? Role::kGreen
                     : (pr.name == "blue" || pr.name == "b") ? Role::kBlue
                     : pr.name == "quality" ? Role::kQuality : Role::kOther;
        if (r != Role::kOther && pr.is_list)
          return text_error(ErrorCode::kParse, name, begin, line_pos,
                            fmt::format("vertex property '{}' must be a scalar", pr.name));
        pr.role = r;
      } else if (el.name == "face" && pr.is_list && (pr.name == "vertex_indices" || pr.name == "vertex_index")) {
        if (is_float_type(pr.type))
          return text_error(ErrorCode::kParse, name, begin, line_pos, "face indices must be an integer type");
        pr.role = Role::kIndices;
      }
      el.props.push_back(std::move(pr));
      continue;
    }
    return text_error(ErrorCode::kParse, name, begin, line_pos,
                      fmt::format("expected a PLY header line (format, element, property, comment, end_header), "
                                  "found '{}'", excerpt(tok[0].data(), tok[0].data() + tok[0].size())));
  }
  if (!ended) return text_error(ErrorCode::kTruncated, name, begin, p, "file ends before 'end_header'");
  if (!enc) return text_error(ErrorCode::kParse, name, begin, line_pos, "header has no 'format' line");

  const Element* vertex = nullptr;
  for (const Element& e : elements) {
    if (e.name == "vertex") vertex = &e;
    if (e.name == "face") {
      bool has = false;
      for (const Property& q : e.props) has |= q.role == Role::kIndices;
      if (!has)
        return text_error(ErrorCode::kParse, name, begin, e.header_pos,
                          "face element has no vertex_indices list");
    }
  }
  if (!vertex) return text_error(ErrorCode::kParse, name, begin, line_pos, "header has no vertex element");
  {
    bool x = false, y = false, z = false;
    for (const Property& q : vertex->props) {
      x |= q.role == Role::kX;
      y |= q.role == Role::kY;
      z |= q.role == Role::kZ;
    }
    if (!x || !y || !z)
      return text_error(ErrorCode::kParse, name, begin, vertex->header_pos,
                        "vertex element needs properties x, y and z");
    if (vertex->count > kMaxVertices)
      return text_error(ErrorCode::kLimit, name, begin, vertex->header_pos, "too many vertices for a tessera Mesh");
  }

  if (*enc == Encoding::kAscii) {
    AsciiSource src(begin, p, end, name);
    return read_body(src, elements, true, name, begin);
  }
  const auto* ub = bytes.data();
  BinarySource src(ub, ub + (p - begin), ub + bytes.size(), *enc == Encoding::kBig, name);
  return read_body(src, elements, false, name, begin);
}

void write_ply(const Mesh& mesh, bool ascii, std::string& out) {
  const bool q = !mesh.vertex_quality().empty();
  const bool c = !mesh.vertex_colors().empty();
  std::uint32_t max_degree = 0;
  for (std::size_t f = 0; f < mesh.num_faces(); ++f)
    max_degree = std::max(max_degree, mesh.face_degree(FaceId(static_cast<std::uint32_t>(f))));
  const bool wide_count = max_degree > 255;
  const bool wide_index = mesh.num_vertices() > 0x7fffffffu;

  out += "ply\n";
  out += ascii ? "format ascii 1.0\n" : "format binary_little_endian 1.0\n";
  out += "comment written by tessera\n";
  out += fmt::format("element vertex {}\nproperty float x\nproperty float y\nproperty float z\n", mesh.num_vertices());
  if (q) out += "property float quality\n";
  if (c) out += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  out += fmt::format("element face {}\nproperty list {} {} vertex_indices\nend_header\n", mesh.num_faces(),
                     wide_count ? "uint" : "uchar", wide_index ? "uint" : "int");
  const auto pos = mesh.positions();
  if (ascii) {
    TextOut o(out);
    o.reserve_more(mesh.num_vertices() * 40 + mesh.num_corners() * 9);
    for (std::size_t i = 0; i < pos.size(); ++i) {
      o.put_float(pos[i].x);
      o.put(' ');
      o.put_float(pos[i].y);
      o.put(' ');
      o.put_float(pos[i].z);
      if (q) {
        o.put(' ');
        o.put_float(mesh.vertex_quality()[i]);
      }
      if (c)
        for (std::uint8_t k : mesh.vertex_colors()[i]) {
          o.put(' ');
          o.put_uint(k);
        }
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
    return;
  }
  const std::size_t vrec = 12 + (q ? 4 : 0) + (c ? 3 : 0);
  const std::size_t start = out.size();
  out.resize(start + pos.size() * vrec + mesh.num_faces() * (wide_count ? 4 : 1) + mesh.num_corners() * 4);
  char* w = out.data() + start;
  auto put = [&w](auto v) {
    unsigned char b[sizeof(v)];
    std::memcpy(b, &v, sizeof(v));
    if constexpr (std::endian::native == std::endian::big) std::reverse(b, b + sizeof(v));
    std::memcpy(w, b, sizeof(v));
    w += sizeof(v);
  };
  for (std::size_t i = 0; i < pos.size(); ++i) {
    put(pos[i].x);
    put(pos[i].y);
    put(pos[i].z);
    if (q) put(mesh.vertex_quality()[i]);
    if (c)
      for (std::uint8_t k : mesh.vertex_colors()[i]) put(k);
  }
  const auto fb = mesh.face_begin();
  const auto idx = mesh.indices();
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    const std::uint32_t deg = fb[f + 1] - fb[f];
    if (wide_count) put(deg);
    else put(static_cast<std::uint8_t>(deg));
    for (std::uint32_t k = fb[f]; k < fb[f + 1]; ++k) put(idx[k].value);
  }
}

}  // namespace tessera::io::detail
