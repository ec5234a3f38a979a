// bench_codecs: tessera's single-rate codec against Draco, meshoptimizer(+zstd) and OpenCTM MG2, side by side.
//
// For every mesh of a corpus folder (default TESSERA_DATA_DIR), in one process, each codec encodes the same
// triangle list with positions on the same quantization grid (q bits over the bounding box's largest side), then
// decodes it back in memory. Reported per (mesh, codec): compressed bytes, bits/vertex, encode and decode speed
// in million triangles per second (best of several in-memory runs), the maximum per-coordinate position error
// (each decoded vertex is matched to its nearest original position with a uniform-grid lookup, so codecs that
// reorder or duplicate vertices are measured the same way), the fraction of original triangles recovered
// (decoded triangles mapped back through that matching, orientation kept), and the decode peak memory measured in
// a fresh child process (peak RSS growth during the second of two decode calls, divided by the indexed mesh size
// 12 B/vertex + 12 B/triangle: the first call pages in the codec's code and read-only tables, ~0.5 MB of
// file-backed pages for tessera's decoder, which are shared and independent of the mesh; the heap is trimmed
// in between, so what is left is the decoder's working memory and its output). Also the valence entropy of each mesh (Shannon entropy of the histogram of vertex
// valences over referenced vertices), the lower bound a valence coder aims at, to set against tessera's
// connectivity bits per vertex.
//
// Peer settings follow each library's own tools: Draco as `draco_encoder -qp Q -cl L` (speed = 10 - L for both
// encoding and decoding speed options, edgebreaker forced); meshoptimizer 0.18 as its README's pipeline
// (integer grid, vertex cache + vertex fetch optimisation, index codec v1 + vertex codec, then zstd -19);
// OpenCTM MG2 with the vertex precision equal to the grid step and LZMA level 9.
//
// A scale mode (--scale L) refines the bunny by L rounds of 1:4 midpoint subdivision (L = 4: 19.3 M triangles)
// and reports encode/decode time and peak memory per codec, each codec in its own child process.
//
// Usage: bench_codecs [DIR] [--bits Q] [--csv FILE] [--codecs a,b] [--meshes a,b] [--min-time S] [--min-runs N]
//                     [--clock wall|cpu] [--no-mem] [--scale L [--scale-codecs a,b] [--scale-csv FILE]] [--work DIR]
#include <malloc.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <unordered_map>
#include <vector>

#include <meshoptimizer.h>
#include <openctm.h>
#include <zstd.h>

#ifdef TESSERA_BENCH_HAVE_DRACO
#include <draco/compression/decode.h>
#include <draco/compression/encode.h>
#include <draco/mesh/mesh.h>
#endif

#include "tessera/codec/codec.h"
#include "tessera/core/mesh.h"
#include "tessera/core/topology.h"
#include "tessera/io/mesh_io.h"

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

// ------------------------------------------------------------------------------------------------------------
// Input: a triangle list in flat arrays plus the quantization grid shared by every codec.
struct Input {
  std::string name;
  tessera::Mesh mesh;                // triangles only (n-gons fan-triangulated on load)
  std::vector<float> pos;            // 3 per vertex
  std::vector<std::uint32_t> tri;    // 3 per triangle
  std::size_t used_vertices = 0;     // vertices referenced by a triangle
  double origin[3] = {0, 0, 0};      // bounding box minimum
  double range = 0;                  // bounding box largest side
  double step = 0;                   // range / (2^bits - 1)
  std::size_t V() const { return pos.size() / 3; }
  std::size_t T() const { return tri.size() / 3; }
};

struct Flat {
  std::vector<float> pos;
  std::vector<std::uint32_t> tri;
};

// A codec's native decoded object; converting it to flat arrays happens outside the timed region.
struct Decoded {
  virtual ~Decoded() = default;
  virtual void to_flat(Flat& out) const = 0;
};

class Codec {
 public:
  virtual ~Codec() = default;
  virtual std::string name() const = 0;
  // Untimed: converts the input into the codec's own mesh type, if it has one.
  virtual void prepare(const Input&, int /*bits*/) {}
  virtual void release() {}
  virtual bool encode(const Input& in, int bits, std::string& out, std::string& err) = 0;
  virtual std::unique_ptr<Decoded> decode(const std::string& bytes, std::string& err) = 0;
  // Connectivity / geometry split when the codec reports it (tessera), else -1.
  virtual double connectivity_bits() const { return -1; }
  virtual double geometry_bits() const { return -1; }
};

struct FlatDecoded : Decoded {
  Flat f;
  void to_flat(Flat& out) const override { out = f; }
};

// ------------------------------------------------------------------------------------------------------------
// tessera
#ifndef BENCH_NO_TESSERA
// "tessera" is the default codec (Edgebreaker + the size-first geometry), "tessera-fast" `--codec fast`, each
// decode a fresh decode_mesh call; "tessera-fast-ctx" the same streams decoded through one tessera::MeshDecoder
// kept for all of this codec's decodes (codec.h: the geometry thread is created once and parked between decodes,
// so the best-of-N runs do not pay its creation, and meshes from 1,024 vertices on pipeline). Its memory column
// is the call's peak: the parked thread's stack (the geometry models, 127 KB) is resident before the call.
class TesseraCodec : public Codec {
 public:
  explicit TesseraCodec(tessera::CodecId id = tessera::CodecId::kEdgebreaker, bool reuse = false)
      : id_(id), reuse_(reuse) {}
  std::string name() const override {
    return id_ != tessera::CodecId::kFast ? "tessera" : reuse_ ? "tessera-fast-ctx" : "tessera-fast";
  }
  bool encode(const Input& in, int bits, std::string& out, std::string& err) override {
    tessera::EncodeOptions opt;
    opt.bits = bits;
    opt.codec = id_;
    auto r = tessera::encode_mesh(in.mesh, opt, &stats_);
    if (!r.ok()) {
      err = r.error().message;
      return false;
    }
    out = std::move(r.value());
    return true;
  }
  struct Dec : Decoded {
    tessera::Mesh m;
    void to_flat(Flat& out) const override {
      out.pos.resize(3 * m.num_vertices());
      std::memcpy(out.pos.data(), m.positions().data(), out.pos.size() * sizeof(float));
      out.tri.clear();
      out.tri.reserve(3 * m.num_faces());
      for (std::size_t f = 0; f < m.num_faces(); ++f) {
        auto vs = m.face(tessera::FaceId(static_cast<std::uint32_t>(f)));
        if (vs.size() != 3) continue;
        for (auto v : vs) out.tri.push_back(v.value);
      }
    }
  };
  std::unique_ptr<Decoded> decode(const std::string& bytes, std::string& err) override {
    const std::span<const std::uint8_t> span(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
    auto r = reuse_ ? decoder_.decode(span) : tessera::decode_mesh(span);
    if (!r.ok()) {
      err = r.error().message;
      return nullptr;
    }
    auto d = std::make_unique<Dec>();
    d->m = std::move(r.value());
    return d;
  }
  double connectivity_bits() const override { return static_cast<double>(stats_.connectivity_bits); }
  double geometry_bits() const override { return static_cast<double>(stats_.geometry_bits); }

 private:
  tessera::CodecId id_;
  bool reuse_;
  tessera::MeshDecoder decoder_;
  tessera::EncodeStats stats_;
};
#endif

// ------------------------------------------------------------------------------------------------------------
// Draco (draco_encoder -qp bits -cl level: speed = 10 - level for encoding and decoding, edgebreaker)
#ifdef TESSERA_BENCH_HAVE_DRACO
class DracoCodec : public Codec {
 public:
  explicit DracoCodec(int level) : level_(level) {}
  std::string name() const override { return "draco-cl" + std::to_string(level_); }
  void prepare(const Input& in, int) override {
    mesh_ = std::make_unique<draco::Mesh>();
    mesh_->set_num_points(static_cast<std::uint32_t>(in.V()));
    draco::GeometryAttribute ga;
    ga.Init(draco::GeometryAttribute::POSITION, nullptr, 3, draco::DT_FLOAT32, false, sizeof(float) * 3, 0);
    const int id = mesh_->AddAttribute(ga, true, static_cast<std::uint32_t>(in.V()));
    mesh_->attribute(id)->buffer()->Write(0, in.pos.data(), in.pos.size() * sizeof(float));
    mesh_->SetNumFaces(in.T());
    for (std::size_t f = 0; f < in.T(); ++f) {
      draco::Mesh::Face face{draco::PointIndex(in.tri[3 * f]), draco::PointIndex(in.tri[3 * f + 1]),
                             draco::PointIndex(in.tri[3 * f + 2])};
      mesh_->SetFace(draco::FaceIndex(static_cast<std::uint32_t>(f)), face);
    }
  }
  void release() override { mesh_.reset(); }
  bool encode(const Input&, int bits, std::string& out, std::string& err) override {
    draco::Encoder enc;
    const int speed = 10 - level_;
    enc.SetSpeedOptions(speed, speed);
    enc.SetAttributeQuantization(draco::GeometryAttribute::POSITION, bits);
    enc.SetEncodingMethod(draco::MESH_EDGEBREAKER_ENCODING);
    draco::EncoderBuffer buf;
    const draco::Status s = enc.EncodeMeshToBuffer(*mesh_, &buf);
    if (!s.ok()) {
      err = s.error_msg_string();
      return false;
    }
    out.assign(buf.data(), buf.size());
    return true;
  }
  struct Dec : Decoded {
    std::unique_ptr<draco::Mesh> m;
    void to_flat(Flat& out) const override {
      const draco::PointAttribute* a = m->GetNamedAttribute(draco::GeometryAttribute::POSITION);
      out.pos.resize(3 * static_cast<std::size_t>(m->num_points()));
      for (std::uint32_t i = 0; i < m->num_points(); ++i) {
        a->GetMappedValue(draco::PointIndex(i), &out.pos[3 * static_cast<std::size_t>(i)]);
      }
      out.tri.resize(3 * static_cast<std::size_t>(m->num_faces()));
      for (std::uint32_t f = 0; f < m->num_faces(); ++f) {
        const auto& face = m->face(draco::FaceIndex(f));
        for (int k = 0; k < 3; ++k) out.tri[3 * static_cast<std::size_t>(f) + k] = face[k].value();
      }
    }
  };
  std::unique_ptr<Decoded> decode(const std::string& bytes, std::string& err) override {
    draco::DecoderBuffer buf;
    buf.Init(bytes.data(), bytes.size());
    draco::Decoder dec;
    auto r = dec.DecodeMeshFromBuffer(&buf);
    if (!r.ok()) {
      err = r.status().error_msg_string();
      return nullptr;
    }
    auto d = std::make_unique<Dec>();
    d->m = std::move(r).value();
    return d;
  }

 private:
  int level_;
  std::unique_ptr<draco::Mesh> mesh_;
};
#endif

// ------------------------------------------------------------------------------------------------------------
// meshoptimizer 0.18 + zstd -19. Stream: zstd( header | index codec bytes | vertex codec bytes ).
class MeshoptCodec : public Codec {
 public:
  std::string name() const override { return "meshopt+zstd"; }
  struct Header {
    std::uint32_t vertex_count, index_count, index_bytes, vertex_bytes, vertex_size, pad;
    double origin[3], step;
  };
  bool encode(const Input& in, int bits, std::string& out, std::string& err) override {
    const std::size_t vsize = bits <= 16 ? 8 : 12;  // vertex codec needs a multiple of 4 bytes
    const std::size_t V = in.V();
    std::vector<std::uint8_t> q(V * vsize, 0);
    for (std::size_t v = 0; v < V; ++v) {
      for (int k = 0; k < 3; ++k) {
        const auto g = static_cast<std::uint32_t>(std::lround((in.pos[3 * v + k] - in.origin[k]) / in.step));
        if (vsize == 8) {
          const auto g16 = static_cast<std::uint16_t>(g);
          std::memcpy(&q[v * vsize + 2 * k], &g16, 2);
        } else {
          std::memcpy(&q[v * vsize + 4 * k], &g, 4);
        }
      }
    }
    std::vector<std::uint32_t> idx(in.tri.size());
    meshopt_optimizeVertexCache(idx.data(), in.tri.data(), in.tri.size(), V);
    std::vector<std::uint8_t> qv(V * vsize);
    const std::size_t nv = meshopt_optimizeVertexFetch(qv.data(), idx.data(), idx.size(), q.data(), V, vsize);
    meshopt_encodeIndexVersion(1);
    std::vector<std::uint8_t> raw(sizeof(Header) + meshopt_encodeIndexBufferBound(idx.size(), nv) +
                                  meshopt_encodeVertexBufferBound(nv, vsize));
    Header h{};
    h.vertex_count = static_cast<std::uint32_t>(nv);
    h.index_count = static_cast<std::uint32_t>(idx.size());
    h.vertex_size = static_cast<std::uint32_t>(vsize);
    for (int k = 0; k < 3; ++k) h.origin[k] = in.origin[k];
    h.step = in.step;
    std::size_t p = sizeof(Header);
    h.index_bytes = static_cast<std::uint32_t>(
        meshopt_encodeIndexBuffer(raw.data() + p, raw.size() - p, idx.data(), idx.size()));
    p += h.index_bytes;
    h.vertex_bytes = static_cast<std::uint32_t>(meshopt_encodeVertexBuffer(raw.data() + p, raw.size() - p,
                                                                           qv.data(), nv, vsize));
    p += h.vertex_bytes;
    if (h.index_bytes == 0 || h.vertex_bytes == 0) {
      err = "meshoptimizer encode failed";
      return false;
    }
    std::memcpy(raw.data(), &h, sizeof(Header));
    out.resize(ZSTD_compressBound(p));
    const std::size_t z = ZSTD_compress(out.data(), out.size(), raw.data(), p, 19);
    if (ZSTD_isError(z)) {
      err = ZSTD_getErrorName(z);
      return false;
    }
    out.resize(z);
    return true;
  }
  std::unique_ptr<Decoded> decode(const std::string& bytes, std::string& err) override {
    const unsigned long long n = ZSTD_getFrameContentSize(bytes.data(), bytes.size());
    if (n == ZSTD_CONTENTSIZE_ERROR || n == ZSTD_CONTENTSIZE_UNKNOWN || n < sizeof(Header)) {
      err = "bad zstd frame";
      return nullptr;
    }
    std::vector<std::uint8_t> raw(n);
    const std::size_t z = ZSTD_decompress(raw.data(), raw.size(), bytes.data(), bytes.size());
    if (ZSTD_isError(z) || z != n) {
      err = "zstd decompress failed";
      return nullptr;
    }
    Header h;
    std::memcpy(&h, raw.data(), sizeof(Header));
    if (sizeof(Header) + std::uint64_t(h.index_bytes) + h.vertex_bytes > n) {
      err = "bad header";
      return nullptr;
    }
    auto d = std::make_unique<FlatDecoded>();
    d->f.tri.resize(h.index_count);
    const std::uint8_t* p = raw.data() + sizeof(Header);
    if (meshopt_decodeIndexBuffer(d->f.tri.data(), h.index_count, 4, p, h.index_bytes) != 0) {
      err = "index decode failed";
      return nullptr;
    }
    p += h.index_bytes;
    std::vector<std::uint8_t> qv(std::size_t(h.vertex_count) * h.vertex_size);
    if (meshopt_decodeVertexBuffer(qv.data(), h.vertex_count, h.vertex_size, p, h.vertex_bytes) != 0) {
      err = "vertex decode failed";
      return nullptr;
    }
    d->f.pos.resize(3 * std::size_t(h.vertex_count));
    const float o[3] = {float(h.origin[0]), float(h.origin[1]), float(h.origin[2])};
    const float s = float(h.step);
    for (std::size_t v = 0; v < h.vertex_count; ++v) {
      for (int k = 0; k < 3; ++k) {
        std::uint32_t g;
        if (h.vertex_size == 8) {
          std::uint16_t g16;
          std::memcpy(&g16, &qv[v * 8 + 2 * k], 2);
          g = g16;
        } else {
          std::memcpy(&g, &qv[v * 12 + 4 * k], 4);
        }
        d->f.pos[3 * v + k] = o[k] + s * float(g);
      }
    }
    return d;
  }
};

// ------------------------------------------------------------------------------------------------------------
// OpenCTM MG2, vertex precision = grid step, LZMA level 9.
class OpenCtmCodec : public Codec {
 public:
  std::string name() const override { return "openctm-mg2"; }
  static CTMuint write_fn(const void* buf, CTMuint count, void* user) {
    static_cast<std::string*>(user)->append(static_cast<const char*>(buf), count);
    return count;
  }
  struct Reader {
    const std::string* s;
    std::size_t pos;
  };
  static CTMuint read_fn(void* buf, CTMuint count, void* user) {
    auto* r = static_cast<Reader*>(user);
    const std::size_t n = std::min<std::size_t>(count, r->s->size() - r->pos);
    std::memcpy(buf, r->s->data() + r->pos, n);
    r->pos += n;
    return static_cast<CTMuint>(n);
  }
  bool encode(const Input& in, int, std::string& out, std::string& err) override {
    CTMcontext ctx = ctmNewContext(CTM_EXPORT);
    ctmCompressionMethod(ctx, CTM_METHOD_MG2);
    ctmCompressionLevel(ctx, 9);
    ctmVertexPrecision(ctx, static_cast<CTMfloat>(in.step));
    ctmDefineMesh(ctx, in.pos.data(), static_cast<CTMuint>(in.V()), in.tri.data(), static_cast<CTMuint>(in.T()),
                  nullptr);
    out.clear();
    ctmSaveCustom(ctx, write_fn, &out);
    const CTMenum e = ctmGetError(ctx);
    ctmFreeContext(ctx);
    if (e != CTM_NONE) {
      err = ctmErrorString(e);
      return false;
    }
    return true;
  }
  struct Dec : Decoded {
    CTMcontext ctx = nullptr;
    ~Dec() override {
      if (ctx) ctmFreeContext(ctx);
    }
    void to_flat(Flat& out) const override {
      const CTMuint nv = ctmGetInteger(ctx, CTM_VERTEX_COUNT), nt = ctmGetInteger(ctx, CTM_TRIANGLE_COUNT);
      const CTMfloat* p = ctmGetFloatArray(ctx, CTM_VERTICES);
      const CTMuint* t = ctmGetIntegerArray(ctx, CTM_INDICES);
      out.pos.assign(p, p + 3 * std::size_t(nv));
      out.tri.assign(t, t + 3 * std::size_t(nt));
    }
  };
  std::unique_ptr<Decoded> decode(const std::string& bytes, std::string& err) override {
    auto d = std::make_unique<Dec>();
    d->ctx = ctmNewContext(CTM_IMPORT);
    Reader r{&bytes, 0};
    ctmLoadCustom(d->ctx, read_fn, &r);
    const CTMenum e = ctmGetError(d->ctx);
    if (e != CTM_NONE) {
      err = ctmErrorString(e);
      return nullptr;
    }
    return d;
  }
};

std::vector<std::string> all_codec_names() {
  std::vector<std::string> v;
#ifndef BENCH_NO_TESSERA
  v.push_back("tessera");
  v.push_back("tessera-fast");
  v.push_back("tessera-fast-ctx");
#endif
#ifdef TESSERA_BENCH_HAVE_DRACO
  v.push_back("draco-cl7");
  v.push_back("draco-cl10");
#endif
  v.push_back("meshopt+zstd");
  v.push_back("openctm-mg2");
  return v;
}

std::unique_ptr<Codec> make_codec(const std::string& name) {
#ifndef BENCH_NO_TESSERA
  if (name == "tessera") return std::make_unique<TesseraCodec>();
  if (name == "tessera-fast") return std::make_unique<TesseraCodec>(tessera::CodecId::kFast);
  if (name == "tessera-fast-ctx") return std::make_unique<TesseraCodec>(tessera::CodecId::kFast, true);
#endif
#ifdef TESSERA_BENCH_HAVE_DRACO
  if (name == "draco-cl7") return std::make_unique<DracoCodec>(7);
  if (name == "draco-cl10") return std::make_unique<DracoCodec>(10);
#endif
  if (name == "meshopt+zstd") return std::make_unique<MeshoptCodec>();
  if (name == "openctm-mg2") return std::make_unique<OpenCtmCodec>();
  return nullptr;
}

// ------------------------------------------------------------------------------------------------------------
// Loading and preparing a mesh.
bool load_mesh(const std::string& path, tessera::Mesh& out, std::string& err) {
  auto r = tessera::read_mesh(path);
  if (!r.ok()) {
    err = r.error().message;
    return false;
  }
  out = std::move(r.value());
  return true;
}

// Fan-triangulates n-gons (the corpus is all triangles; this only keeps other folders usable).
tessera::Mesh triangulated(const tessera::Mesh& m) {
  if (m.all_triangles()) return m;
  tessera::Mesh t;
  t.reserve_vertices(m.num_vertices());
  for (auto p : m.positions()) t.add_vertex(p);
  for (std::size_t f = 0; f < m.num_faces(); ++f) {
    auto vs = m.face(tessera::FaceId(static_cast<std::uint32_t>(f)));
    for (std::size_t k = 1; k + 1 < vs.size(); ++k) t.add_triangle(vs[0], vs[k], vs[k + 1]);
  }
  return t;
}

void make_input(Input& in, tessera::Mesh m, int bits) {
  in.mesh = triangulated(m);
  const tessera::Mesh& t = in.mesh;
  in.pos.resize(3 * t.num_vertices());
  std::memcpy(in.pos.data(), t.positions().data(), in.pos.size() * sizeof(float));
  in.tri.resize(3 * t.num_faces());
  for (std::size_t c = 0; c < in.tri.size(); ++c) in.tri[c] = t.indices()[c].value;
  std::vector<std::uint8_t> used(t.num_vertices(), 0);
  for (auto v : in.tri) used[v] = 1;
  in.used_vertices = static_cast<std::size_t>(std::count(used.begin(), used.end(), 1));
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (std::size_t v = 0; v < t.num_vertices(); ++v) {
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], double(in.pos[3 * v + k]));
      hi[k] = std::max(hi[k], double(in.pos[3 * v + k]));
    }
  }
  in.range = 0;
  for (int k = 0; k < 3; ++k) {
    in.origin[k] = t.num_vertices() ? lo[k] : 0;
    in.range = std::max(in.range, t.num_vertices() ? hi[k] - lo[k] : 0.0);
  }
  if (in.range <= 0) in.range = 1;
  in.step = in.range / double((1ull << bits) - 1);
}

// Shannon entropy (bits per vertex) of the valence histogram over referenced vertices; valence = number of
// distinct neighbours.
double valence_entropy(const Input& in) {
  std::vector<std::uint64_t> edges;
  edges.reserve(in.tri.size());
  for (std::size_t f = 0; f < in.T(); ++f) {
    for (int k = 0; k < 3; ++k) {
      std::uint64_t a = in.tri[3 * f + k], b = in.tri[3 * f + (k + 1) % 3];
      if (a == b) continue;
      if (a > b) std::swap(a, b);
      edges.push_back(a << 32 | b);
    }
  }
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  std::vector<std::uint32_t> val(in.V(), 0);
  for (auto e : edges) {
    ++val[e >> 32];
    ++val[e & 0xffffffffu];
  }
  std::vector<std::uint8_t> used(in.V(), 0);
  for (auto v : in.tri) used[v] = 1;
  std::map<std::uint32_t, std::uint64_t> hist;
  std::uint64_t n = 0;
  for (std::size_t v = 0; v < in.V(); ++v) {
    if (!used[v]) continue;
    ++hist[val[v]];
    ++n;
  }
  double h = 0;
  for (auto& [k, c] : hist) {
    const double p = double(c) / double(n);
    h -= p * std::log2(p);
  }
  return h;
}

// ------------------------------------------------------------------------------------------------------------
// Nearest original position per decoded vertex in the max-norm (per-coordinate error): uniform grid, expanding
// shells of cells until the shell's half-width covers the best distance found.
class NearestGrid {
 public:
  explicit NearestGrid(const Input& in) : in_(in) {
    const std::size_t n = std::max<std::size_t>(in.V(), 1);
    h_ = std::max(in.range * 2.0 / std::sqrt(double(n)), in.step);
    cells_.reserve(n);
    order_.resize(in.V());
    std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed(in.V());
    for (std::size_t v = 0; v < in.V(); ++v) keyed[v] = {key(cell(&in.pos[3 * v])), std::uint32_t(v)};
    std::sort(keyed.begin(), keyed.end());
    for (std::size_t i = 0; i < keyed.size(); ++i) {
      order_[i] = keyed[i].second;
      auto [it, fresh] = cells_.try_emplace(keyed[i].first, std::uint32_t(i), std::uint32_t(i + 1));
      if (!fresh) it->second.second = std::uint32_t(i + 1);
    }
  }
  // Index of the original vertex nearest to p in the max-norm (UINT32_MAX if the mesh is empty); *dist = that
  // distance.
  std::uint32_t nearest(const float* p, double* dist) const {
    const auto c = cell(p);
    double best = INFINITY;
    std::uint32_t arg = UINT32_MAX;
    for (int r = 0; r <= 4096; ++r) {
      for (int dx = -r; dx <= r; ++dx)
        for (int dy = -r; dy <= r; ++dy)
          for (int dz = -r; dz <= r; ++dz) {
            if (std::max({std::abs(dx), std::abs(dy), std::abs(dz)}) != r) continue;  // shell only
            auto it = cells_.find(key({c[0] + dx, c[1] + dy, c[2] + dz}));
            if (it == cells_.end()) continue;
            for (std::uint32_t i = it->second.first; i < it->second.second; ++i) {
              const std::uint32_t v = order_[i];
              double d = 0;
              for (int k = 0; k < 3; ++k) d = std::max(d, std::abs(double(p[k]) - double(in_.pos[3 * v + k])));
              if (d < best || (d == best && v < arg)) best = d, arg = v;
            }
          }
      // Every point within max-norm distance r*h of p lies in the shells searched so far.
      if (arg != UINT32_MAX && best <= r * h_) break;
      if (r > 64 && arg != UINT32_MAX) break;  // far outlier: good enough
    }
    *dist = best;
    return arg;
  }

 private:
  std::array<std::int64_t, 3> cell(const float* p) const {
    return {std::int64_t(std::floor((p[0] - in_.origin[0]) / h_)), std::int64_t(std::floor((p[1] - in_.origin[1]) / h_)),
            std::int64_t(std::floor((p[2] - in_.origin[2]) / h_))};
  }
  static std::uint64_t key(std::array<std::int64_t, 3> c) {
    return (std::uint64_t(c[0] + (1 << 20)) & 0x1fffff) << 42 | (std::uint64_t(c[1] + (1 << 20)) & 0x1fffff) << 21 |
           (std::uint64_t(c[2] + (1 << 20)) & 0x1fffff);
  }
  const Input& in_;
  double h_;
  std::unordered_map<std::uint64_t, std::pair<std::uint32_t, std::uint32_t>> cells_;
  std::vector<std::uint32_t> order_;
};

struct Accuracy {
  double max_err = 0;    // max over decoded vertices of the per-coordinate distance to the nearest original
  double tri_match = 0;  // fraction of original triangles (oriented triples of grid points) found in the output
};

// Original vertices that quantize to the same grid point are indistinguishable after decoding; every original
// vertex is represented by the smallest id on its grid point, and triangles are compared through that map. A
// decoded vertex is identified by its own grid point when that point holds an original vertex (exact for codecs
// on the shared grid, immune to float rounding at cell borders), else by its nearest original.
struct GridIds {
  std::vector<std::uint32_t> rep;                         // original vertex -> representative
  std::unordered_map<std::uint64_t, std::uint32_t> at;    // grid point -> representative
  bool usable = false;                                    // bits <= 21: a grid point packs into 63 bits
  std::uint64_t key_of(const Input& in, const float* p) const {
    std::uint64_t key = 0;
    for (int k = 0; k < 3; ++k) {
      const long long g = std::llround((double(p[k]) - in.origin[k]) / in.step);
      if (g < 0 || g >= (1ll << 21)) return UINT64_MAX;
      key = key << 21 | std::uint64_t(g);
    }
    return key;
  }
};

GridIds grid_ids(const Input& in, int bits) {
  GridIds g;
  g.usable = bits <= 21;
  std::vector<std::pair<std::array<std::int64_t, 3>, std::uint32_t>> q(in.V());
  for (std::size_t v = 0; v < in.V(); ++v) {
    for (int k = 0; k < 3; ++k) q[v].first[k] = std::llround((double(in.pos[3 * v + k]) - in.origin[k]) / in.step);
    q[v].second = std::uint32_t(v);
  }
  std::sort(q.begin(), q.end());
  g.rep.resize(in.V());
  for (std::size_t i = 0; i < q.size();) {
    std::size_t j = i;
    while (j < q.size() && q[j].first == q[i].first) ++j;
    for (std::size_t k = i; k < j; ++k) g.rep[q[k].second] = q[i].second;
    if (g.usable) g.at.emplace(g.key_of(in, &in.pos[3 * q[i].second]), q[i].second);
    i = j;
  }
  return g;
}

Accuracy measure_accuracy(const Input& in, const NearestGrid& grid, const GridIds& ids, const Flat& d) {
  const std::vector<std::uint32_t>& rep = ids.rep;
  Accuracy a;
  const std::size_t nv = d.pos.size() / 3;
  std::vector<std::uint32_t> map(nv);
  for (std::size_t v = 0; v < nv; ++v) {
    double dist;
    const std::uint32_t o = grid.nearest(&d.pos[3 * v], &dist);
    if (o == UINT32_MAX) {
      a.max_err = INFINITY;
      map[v] = UINT32_MAX;
      continue;
    }
    map[v] = rep[o];
    if (ids.usable) {
      auto it = ids.at.find(ids.key_of(in, &d.pos[3 * v]));
      if (it != ids.at.end()) map[v] = it->second;
    }
    a.max_err = std::max(a.max_err, dist);
  }
  // Oriented triangles as their lexicographically smallest rotation, compared as sorted multisets.
  auto canon = [](std::uint32_t a0, std::uint32_t a1, std::uint32_t a2) {
    return std::min({std::array<std::uint32_t, 3>{a0, a1, a2}, std::array<std::uint32_t, 3>{a1, a2, a0},
                     std::array<std::uint32_t, 3>{a2, a0, a1}});
  };
  std::vector<std::array<std::uint32_t, 3>> A, B;
  A.reserve(in.T());
  for (std::size_t f = 0; f < in.T(); ++f)
    A.push_back(canon(rep[in.tri[3 * f]], rep[in.tri[3 * f + 1]], rep[in.tri[3 * f + 2]]));
  B.reserve(d.tri.size() / 3);
  for (std::size_t f = 0; f + 2 < d.tri.size(); f += 3) {
    if (d.tri[f] >= nv || d.tri[f + 1] >= nv || d.tri[f + 2] >= nv) continue;
    B.push_back(canon(map[d.tri[f]], map[d.tri[f + 1]], map[d.tri[f + 2]]));
  }
  std::sort(A.begin(), A.end());
  std::sort(B.begin(), B.end());
  std::size_t i = 0, j = 0, common = 0;
  while (i < A.size() && j < B.size()) {
    if (A[i] == B[j]) ++common, ++i, ++j;
    else if (A[i] < B[j]) ++i;
    else ++j;
  }
  a.tri_match = A.empty() ? 1.0 : double(common) / double(A.size());
  return a;
}

// ------------------------------------------------------------------------------------------------------------
// Memory: /proc/self/status fields, peak reset via /proc/self/clear_refs ("5" resets VmHWM to VmRSS).
std::uint64_t proc_status_kb(const char* field) {
  std::ifstream f("/proc/self/status");
  std::string line;
  const std::size_t n = std::strlen(field);
  while (std::getline(f, line)) {
    if (line.compare(0, n, field) == 0 && line.size() > n && line[n] == ':') {
      return std::strtoull(line.c_str() + n + 1, nullptr, 10);
    }
  }
  return 0;
}
void reset_peak_rss() {
  malloc_trim(0);
  std::ofstream f("/proc/self/clear_refs");
  f << "5";
}
struct PeakScope {  // peak RSS growth (bytes) from construction to read()
  std::uint64_t base_kb;
  PeakScope() {
    reset_peak_rss();
    base_kb = proc_status_kb("VmRSS");
  }
  std::uint64_t read() const {
    const std::uint64_t hwm = proc_status_kb("VmHWM");
    return hwm > base_kb ? (hwm - base_kb) * 1024 : 0;
  }
};

// The running binary, even if it has been rebuilt (unlinked) since it started.
std::string self_exe() { return "/proc/self/exe"; }

// Runs this binary with `args` and returns its stdout (empty on failure).
std::string run_child(const std::vector<std::string>& args) {
  int fds[2];
  if (pipe(fds) != 0) return {};
  const pid_t pid = fork();
  if (pid == 0) {
    dup2(fds[1], 1);
    close(fds[0]);
    close(fds[1]);
    std::vector<char*> argv;
    const std::string exe = self_exe();
    argv.push_back(const_cast<char*>(exe.c_str()));
    for (auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(exe.c_str(), argv.data());
    _exit(127);
  }
  close(fds[1]);
  std::string out;
  char buf[4096];
  ssize_t n;
  while ((n = read(fds[0], buf, sizeof buf)) > 0) out.append(buf, std::size_t(n));
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) return {};
  return out;
}

bool read_bytes(const std::string& path, std::string& out) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return false;
  std::ostringstream ss;
  ss << f.rdbuf();
  out = ss.str();
  return true;
}
bool write_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream f(path, std::ios::binary);
  f.write(bytes.data(), std::streamsize(bytes.size()));
  return bool(f);
}

// Child: decode FILE with CODEC once in a fresh process; prints "peak_bytes vertices triangles".
int mem_child(const std::string& codec_name, const std::string& file) {
  auto codec = make_codec(codec_name);
  std::string bytes, err;
  if (!codec || !read_bytes(file, bytes)) return 2;
  std::unique_ptr<Decoded> d;
  std::uint64_t peak;
  if (!codec->decode(bytes, err)) {  // warm-up: code and tables paged in, its memory freed before the measure
    std::fprintf(stderr, "mem-child: %s\n", err.c_str());
    return 1;
  }
  {
    PeakScope scope;
    d = codec->decode(bytes, err);
    peak = scope.read();
  }
  if (!d) {
    std::fprintf(stderr, "mem-child: %s\n", err.c_str());
    return 1;
  }
  Flat f;
  d->to_flat(f);
  std::printf("%llu %zu %zu\n", (unsigned long long)peak, f.pos.size() / 3, f.tri.size() / 3);
  return 0;
}

// ------------------------------------------------------------------------------------------------------------
// Timing: best of at least min_runs runs, repeating until min_time seconds have been spent.
struct TimingOptions {
  int min_runs = 3;
  double min_time = 0.3;
  int max_runs = 200;
};

double cpu_seconds() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

// Best wall time and best process CPU time over the runs ({-1, -1} if a run fails). CPU time is the steadier
// figure on a loaded machine; it sums the threads of the two that use a second one (tessera-fast on its large
// meshes, tessera-fast-ctx from 1,024 vertices, with its thread's polling), so it compares work, wall time latency.
struct Times {
  double wall = -1, cpu = -1;
};
// `after` runs outside the timed region after every run (releasing the decoded result).
template <class F, class After = void (*)()>
Times best_time(const TimingOptions& t, F&& f, After after = [] {}) {
  double best = INFINITY, best_cpu = INFINITY, total = 0;
  for (int r = 0; r < t.max_runs && (r < t.min_runs || total < t.min_time); ++r) {
    const double c0 = cpu_seconds();
    const auto t0 = Clock::now();
    if (!f()) return {};
    const double s = std::chrono::duration<double>(Clock::now() - t0).count();
    best_cpu = std::min(best_cpu, cpu_seconds() - c0);
    best = std::min(best, s);
    total += s;
    after();
  }
  return {best, best_cpu};
}

// ------------------------------------------------------------------------------------------------------------
struct Row {
  std::string mesh, codec;
  std::size_t V = 0, T = 0, Vout = 0, Tout = 0;
  double valence_H = 0;
  std::uint64_t bytes = 0;
  double enc_s = 0, dec_s = 0;          // best wall times
  double enc_cpu = 0, dec_cpu = 0;      // best process CPU times
  double enc_t = 0, dec_t = 0;          // the ones shown in the table (--clock)
  double conn_bits = -1, geom_bits = -1;
  Accuracy acc;
  double step = 0;
  std::int64_t mem_peak = -1;   // decode peak RSS growth, bytes (-1: not measured)
  bool ok = false;
  std::string error;
  double bpv() const { return V ? 8.0 * double(bytes) / double(V) : 0; }
  double mesh_bytes() const { return 12.0 * double(Vout) + 12.0 * double(Tout); }
};

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> v;
  std::stringstream ss(s);
  std::string x;
  while (std::getline(ss, x, sep))
    if (!x.empty()) v.push_back(x);
  return v;
}

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

struct Options {
  std::string dir = TESSERA_DATA_DIR;
  int bits = 12;
  std::string csv;
  std::vector<std::string> codecs, meshes;
  TimingOptions timing;
  bool mem = true;
  int scale = 0;
  std::vector<std::string> scale_codecs;
  std::string scale_csv;
  std::string work;
  std::string scale_mesh = "bunny00";
  bool cpu_clock = false;  // --clock cpu: table speeds from process CPU time instead of wall time
};

const Row* find_row(const std::vector<Row>& rows, const std::string& mesh, const std::string& codec) {
  for (auto& r : rows)
    if (r.mesh == mesh && r.codec == codec && r.ok) return &r;
  return nullptr;
}

void print_and_write(const Options& opt, std::vector<Row> rows_in, const std::vector<std::string>& codecs) {
  for (auto& r : rows_in) {
    r.enc_t = opt.cpu_clock ? r.enc_cpu : r.enc_s;
    r.dec_t = opt.cpu_clock ? r.dec_cpu : r.dec_s;
  }
  std::vector<Row> rows = rows_in;
  // TOTAL row per codec: sums over the meshes where every codec succeeded.
  std::vector<std::string> meshes;
  for (auto& r : rows_in)
    if (std::find(meshes.begin(), meshes.end(), r.mesh) == meshes.end()) meshes.push_back(r.mesh);
  for (auto& c : codecs) {
    Row t;
    t.mesh = "TOTAL";
    t.codec = c;
    t.ok = true;
    t.conn_bits = 0;
    double hv = 0;
    bool have_conn = true;
    std::size_t used = 0;
    for (auto& m : meshes) {
      const Row* r = find_row(rows_in, m, c);
      if (!r) {
        t.ok = false;
        t.error = "missing " + m;
        continue;
      }
      t.V += r->V, t.T += r->T, t.Vout += r->Vout, t.Tout += r->Tout, t.bytes += r->bytes;
      t.enc_s += r->enc_s, t.dec_s += r->dec_s, t.enc_cpu += r->enc_cpu, t.dec_cpu += r->dec_cpu;
      t.enc_t += r->enc_t, t.dec_t += r->dec_t;
      t.acc.max_err = std::max(t.acc.max_err, r->acc.max_err / r->step);  // in steps for the total
      t.acc.tri_match += r->acc.tri_match * double(r->T);
      t.mem_peak = std::max<std::int64_t>(t.mem_peak, r->mem_peak < 0 ? -1 : std::int64_t(r->mem_peak));
      if (r->conn_bits < 0) have_conn = false;
      else t.conn_bits += r->conn_bits, t.geom_bits = std::max(0.0, t.geom_bits) + r->geom_bits;
      hv += r->valence_H * double(r->V);
      used += r->V;
    }
    if (!have_conn) t.conn_bits = -1, t.geom_bits = -1;
    t.valence_H = used ? hv / double(used) : 0;
    t.acc.tri_match = t.T ? t.acc.tri_match / double(t.T) : 0;
    t.step = 1;  // max_err already in steps
    rows.push_back(t);
  }
  // Memory ratio for the total: the worst mesh.
  auto mem_ratio = [&](const Row& r) -> double {
    if (r.mesh != "TOTAL") return r.mem_peak < 0 ? -1 : double(r.mem_peak) / r.mesh_bytes();
    double worst = -1;
    for (auto& m : meshes) {
      const Row* x = find_row(rows_in, m, r.codec);
      if (x && x->mem_peak >= 0) worst = std::max(worst, double(x->mem_peak) / x->mesh_bytes());
    }
    return worst;
  };
  auto ref_row = [&](const Row& r) -> const Row* {
    for (auto& x : rows)
      if (x.mesh == r.mesh && x.codec == "draco-cl10" && x.ok) return &x;
    return nullptr;
  };

  std::printf("\n### Codecs at %d bits (corpus: %s; speeds from best %s time)\n\n", opt.bits, opt.dir.c_str(),
              opt.cpu_clock ? "process CPU" : "wall");
  std::printf("| mesh | V | T | valence H | codec | bytes | bits/vertex | conn bits/v | enc Mtri/s | dec Mtri/s | "
              "max err (steps) | tri match | dec peak / mesh | size ×cl10 | enc ×cl10 | dec ×cl10 |\n");
  std::printf("|---|---:|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  for (auto& r : rows) {
    if (!r.ok) {
      std::printf("| %s | %zu | %zu | %.3f | %s | FAILED: %s |||||||||||\n", r.mesh.c_str(), r.V, r.T, r.valence_H,
                  r.codec.c_str(), r.error.c_str());
      continue;
    }
    const Row* d = ref_row(r);
    const double enc = double(r.T) / r.enc_t / 1e6, dec = double(r.T) / r.dec_t / 1e6;
    const double mr = mem_ratio(r);
    std::string conn = r.conn_bits >= 0 ? fmt("%.3f", r.conn_bits / double(r.V)) : "–";
    std::string sz = d ? fmt("%.3f", double(r.bytes) / double(d->bytes)) : "–";
    std::string ex = d ? fmt("%.2f", d->enc_t / r.enc_t) : "–";
    std::string dx = d ? fmt("%.2f", d->dec_t / r.dec_t) : "–";
    std::printf("| %s | %zu | %zu | %.3f | %s | %llu | %.3f | %s | %.2f | %.2f | %.3f | %.4f | %s | %s | %s | %s |\n",
                r.mesh.c_str(), r.V, r.T, r.valence_H, r.codec.c_str(), (unsigned long long)r.bytes, r.bpv(),
                conn.c_str(), enc, dec, r.acc.max_err / r.step, r.acc.tri_match,
                mr >= 0 ? fmt("%.2f", mr).c_str() : "–", sz.c_str(), ex.c_str(), dx.c_str());
  }

  // Targets summary (tessera vs draco-cl10).
  if (std::find(codecs.begin(), codecs.end(), "tessera") != codecs.end() &&
      std::find(codecs.begin(), codecs.end(), "draco-cl10") != codecs.end()) {
    double worst_size = 0, worst_dec = INFINITY, worst_enc = INFINITY, worst_mem = 0;
    std::string ws, wd, we, wm;
    for (auto& m : meshes) {
      const Row* t = find_row(rows_in, m, "tessera");
      const Row* d = find_row(rows_in, m, "draco-cl10");
      if (!t || !d) continue;
      const double s = double(t->bytes) / double(d->bytes), de = d->dec_t / t->dec_t, en = d->enc_t / t->enc_t;
      if (s > worst_size) worst_size = s, ws = m;
      if (de < worst_dec) worst_dec = de, wd = m;
      if (en < worst_enc) worst_enc = en, we = m;
      if (t->mem_peak >= 0) {
        const double mr = double(t->mem_peak) / t->mesh_bytes();
        if (mr > worst_mem) worst_mem = mr, wm = m;
      }
    }
    const Row *tt = nullptr, *dt = nullptr;
    for (auto& r : rows) {
      if (r.mesh == "TOTAL" && r.codec == "tessera" && r.ok) tt = &r;
      if (r.mesh == "TOTAL" && r.codec == "draco-cl10" && r.ok) dt = &r;
    }
    std::printf("\n### Targets (tessera vs draco-cl10, %d bits)\n\n", opt.bits);
    auto yn = [](bool b) { return b ? "MET" : "not met"; };
    std::printf("- size per mesh <= 0.85x: worst %.3f (%s) -> %s\n", worst_size, ws.c_str(), yn(worst_size <= 0.85));
    if (tt && dt) {
      const double s = double(tt->bytes) / double(dt->bytes);
      std::printf("- size corpus total <= 0.80x: %.3f -> %s\n", s, yn(s <= 0.80));
      const double dw = dt->dec_s / tt->dec_s, dc = dt->dec_cpu / tt->dec_cpu, dd = dt->dec_t / tt->dec_t;
      const double ew = dt->enc_s / tt->enc_s, ec = dt->enc_cpu / tt->enc_cpu, ed = dt->enc_t / tt->enc_t;
      std::printf("- decode >= 5x (total triangles / total time): %.2fx -> %s (wall %.2fx, CPU %.2fx; worst mesh "
                  "%.2fx, %s)\n", dd, yn(dd >= 5), dw, dc, worst_dec, wd.c_str());
      std::printf("- encode >= 2x cl10 (total): %.2fx -> %s (wall %.2fx, CPU %.2fx; worst mesh %.2fx, %s)\n", ed,
                  yn(ed >= 2), ew, ec, worst_enc, we.c_str());
      if (tt->conn_bits >= 0) {
        const double cb = tt->conn_bits / double(tt->V);
        std::printf("- connectivity bits/vertex <= valence entropy (corpus total, vertex-weighted): %.3f vs %.3f -> %s\n",
                    cb, tt->valence_H, yn(cb <= tt->valence_H));
      }
    }
    if (!wm.empty()) {
      // The largest mesh is the meaningful figure: on small ones the decoder's fixed allocations dominate.
      const Row* big = nullptr;
      for (auto& m : meshes) {
        const Row* t = find_row(rows_in, m, "tessera");
        if (t && t->mem_peak >= 0 && (!big || t->T > big->T)) big = t;
      }
      std::printf("- decode peak memory <= 2x indexed mesh: largest mesh (%s) %.2fx -> %s; worst mesh %.2fx (%s); "
                  "see the scale run for 19 M triangles\n",
                  big->mesh.c_str(), double(big->mem_peak) / big->mesh_bytes(),
                  yn(double(big->mem_peak) / big->mesh_bytes() <= 2.0), worst_mem, wm.c_str());
    }
  }

  if (!opt.csv.empty()) {
    std::ofstream f(opt.csv);
    f << "mesh,codec,bits,vertices,triangles,vertices_out,triangles_out,valence_entropy,bytes,bits_per_vertex,"
         "connectivity_bits_per_vertex,geometry_bits_per_vertex,encode_seconds,decode_seconds,encode_mtri_s,"
         "decode_mtri_s,max_error,max_error_steps,step,triangle_match,decode_peak_bytes,"
         "decode_peak_ratio,size_vs_draco_cl10,encode_speed_vs_draco_cl10,decode_speed_vs_draco_cl10,encode_cpu_seconds,"
         "decode_cpu_seconds,encode_cpu_vs_draco_cl10,decode_cpu_vs_draco_cl10,error\n";
    for (auto& r : rows) {
      const Row* d = ref_row(r);
      const double mr = mem_ratio(r);
      f << r.mesh << ',' << r.codec << ',' << opt.bits << ',' << r.V << ',' << r.T << ',' << r.Vout << ','
        << r.Tout << ',' << r.valence_H << ',' << r.bytes << ',' << r.bpv() << ','
        << (r.conn_bits >= 0 && r.V ? r.conn_bits / double(r.V) : -1) << ','
        << (r.geom_bits >= 0 && r.V ? r.geom_bits / double(r.V) : -1) << ',' << r.enc_s << ',' << r.dec_s << ','
        << (r.ok ? double(r.T) / r.enc_s / 1e6 : 0) << ',' << (r.ok ? double(r.T) / r.dec_s / 1e6 : 0) << ','
        << (r.mesh == "TOTAL" ? -1 : r.acc.max_err) << ',' << r.acc.max_err / r.step << ','
        << (r.mesh == "TOTAL" ? -1 : r.step) << ','
        << r.acc.tri_match << ',' << r.mem_peak << ',' << mr << ','
        << (d ? double(r.bytes) / double(d->bytes) : -1) << ',' << (d ? d->enc_s / r.enc_s : -1) << ','
        << (d ? d->dec_s / r.dec_s : -1) << ',' << r.enc_cpu << ',' << r.dec_cpu << ','
        << (d && r.enc_cpu > 0 ? d->enc_cpu / r.enc_cpu : -1) << ',' << (d && r.dec_cpu > 0 ? d->dec_cpu / r.dec_cpu : -1)
        << ',' << '"' << r.error << '"' << '\n';
    }
  }
}

// ------------------------------------------------------------------------------------------------------------
// Scale: 1:4 midpoint subdivision (every edge split at its midpoint, each triangle into four).
tessera::Mesh subdivide(const tessera::Mesh& m) {
  const std::size_t V = m.num_vertices(), T = m.num_faces();
  const auto idx = m.indices();
  // Undirected edge keys, sorted once; the midpoint of edge e is vertex V + rank(e).
  std::vector<std::uint64_t> keys(3 * T);
  for (std::size_t f = 0; f < T; ++f)
    for (int k = 0; k < 3; ++k) {
      std::uint64_t a = idx[3 * f + k].value, b = idx[3 * f + (k + 1) % 3].value;
      if (a > b) std::swap(a, b);
      keys[3 * f + k] = a << 32 | b;
    }
  std::vector<std::uint64_t> uniq = keys;
  std::sort(uniq.begin(), uniq.end());
  uniq.erase(std::unique(uniq.begin(), uniq.end()), uniq.end());
  tessera::Mesh out;
  out.reserve_vertices(V + uniq.size());
  out.reserve_faces(4 * T, 12 * T);
  for (auto p : m.positions()) out.add_vertex(p);
  for (auto e : uniq) {
    const auto a = m.position(tessera::VertexId(std::uint32_t(e >> 32)));
    const auto b = m.position(tessera::VertexId(std::uint32_t(e & 0xffffffffu)));
    out.add_vertex((a + b) * 0.5f);
  }
  for (std::size_t f = 0; f < T; ++f) {
    std::uint32_t c[3], mid[3];
    for (int k = 0; k < 3; ++k) {
      c[k] = idx[3 * f + k].value;
      mid[k] = std::uint32_t(V + std::size_t(std::lower_bound(uniq.begin(), uniq.end(), keys[3 * f + k]) - uniq.begin()));
    }
    // mid[k] is on edge (c[k], c[k+1]).
    out.add_triangle(c[0], mid[0], mid[2]);
    out.add_triangle(c[1], mid[1], mid[0]);
    out.add_triangle(c[2], mid[2], mid[1]);
    out.add_triangle(mid[0], mid[1], mid[2]);
  }
  return out;
}

// Child for one codec at scale: prints "key value" lines.
int scale_child(const Options& opt, const std::string& codec_name) {
  auto codec = make_codec(codec_name);
  if (!codec) return 2;
  const std::string path = (fs::path(opt.dir) / (opt.scale_mesh + ".off")).string();
  tessera::Mesh m;
  std::string err;
  if (!load_mesh(path, m, err)) {
    std::fprintf(stderr, "%s: %s\n", path.c_str(), err.c_str());
    return 1;
  }
  auto t0 = Clock::now();
  for (int l = 0; l < opt.scale; ++l) m = subdivide(triangulated(m));
  const double gen_s = std::chrono::duration<double>(Clock::now() - t0).count();
  auto in = std::make_unique<Input>();
  make_input(*in, std::move(m), opt.bits);
  in->mesh.mutable_positions().shrink_to_fit();
  std::printf("vertices %zu\ntriangles %zu\ngenerate_seconds %.3f\n", in->V(), in->T(), gen_s);
  std::fflush(stdout);
  codec->prepare(*in, opt.bits);
  std::string bytes;
  double enc_s, enc_cpu;
  std::uint64_t enc_peak;
  {
    PeakScope scope;
    enc_cpu = cpu_seconds();
    t0 = Clock::now();
    if (!codec->encode(*in, opt.bits, bytes, err)) {
      std::fprintf(stderr, "encode: %s\n", err.c_str());
      return 1;
    }
    enc_s = std::chrono::duration<double>(Clock::now() - t0).count();
    enc_cpu = cpu_seconds() - enc_cpu;
    enc_peak = scope.read();
  }
  const std::size_t V = in->V(), T = in->T();
  codec->release();
  in.reset();  // drop the input so the decode peak is measured on its own
  double dec_s, dec_cpu;
  std::uint64_t dec_peak;
  std::unique_ptr<Decoded> d;
  {
    PeakScope scope;
    dec_cpu = cpu_seconds();
    t0 = Clock::now();
    d = codec->decode(bytes, err);
    dec_s = std::chrono::duration<double>(Clock::now() - t0).count();
    dec_cpu = cpu_seconds() - dec_cpu;
    dec_peak = scope.read();
  }
  if (!d) {
    std::fprintf(stderr, "decode: %s\n", err.c_str());
    return 1;
  }
  const std::uint64_t process_peak = proc_status_kb("VmHWM") * 1024;
  Flat f;
  d->to_flat(f);
  d.reset();
  // A second, warm decode (pages already faulted in once): the speed figure is the better of the two.
  double c0 = cpu_seconds();
  t0 = Clock::now();
  d = codec->decode(bytes, err);
  if (d) {
    dec_s = std::min(dec_s, std::chrono::duration<double>(Clock::now() - t0).count());
    dec_cpu = std::min(dec_cpu, cpu_seconds() - c0);
  }
  std::printf("bytes %zu\nencode_seconds %.3f\nencode_peak_bytes %llu\ndecode_seconds %.3f\ndecode_peak_bytes %llu\n"
              "vertices_out %zu\ntriangles_out %zu\nprocess_peak_bytes %llu\nsame_counts %d\nencode_cpu_seconds %.3f\n"
              "decode_cpu_seconds %.3f\n",
              bytes.size(), enc_s, (unsigned long long)enc_peak, dec_s, (unsigned long long)dec_peak,
              f.pos.size() / 3, f.tri.size() / 3, (unsigned long long)process_peak,
              int(f.pos.size() / 3 == V && f.tri.size() / 3 == T), enc_cpu, dec_cpu);
  return 0;
}

int run_scale(const Options& opt) {
  std::vector<std::string> codecs = opt.scale_codecs;
  if (codecs.empty()) {
#ifndef BENCH_NO_TESSERA
    codecs.push_back("tessera");
#endif
#ifdef TESSERA_BENCH_HAVE_DRACO
    codecs.push_back("draco-cl10");
#endif
  }
  std::printf("\n### Scale: %s refined by %d x 1:4 midpoint subdivision, %d bits\n\n", opt.scale_mesh.c_str(),
              opt.scale, opt.bits);
  std::printf("| codec | V | T | bytes | bits/vertex | encode s (CPU s) | encode Mtri/s | encode peak MB | "
              "decode s (CPU s) | decode Mtri/s | decode peak MB | decode peak / mesh | output V, T |\n");
  std::printf("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|\n");
  std::ofstream csv;
  if (!opt.scale_csv.empty()) {
    csv.open(opt.scale_csv);
    csv << "codec,bits,levels,vertices,triangles,bytes,bits_per_vertex,encode_seconds,encode_peak_bytes,"
           "decode_seconds,decode_peak_bytes,decode_peak_ratio,vertices_out,triangles_out,process_peak_bytes,"
           "encode_cpu_seconds,decode_cpu_seconds\n";
  }
  int rc = 0;
  for (auto& c : codecs) {
    std::vector<std::string> args = {"--scale-child", c, "--scale", std::to_string(opt.scale), "--bits",
                                     std::to_string(opt.bits), opt.dir, "--scale-mesh", opt.scale_mesh};
    const std::string out = run_child(args);
    std::map<std::string, double> kv;
    std::stringstream ss(out);
    std::string k;
    double v;
    while (ss >> k >> v) kv[k] = v;
    if (!kv.count("decode_seconds")) {
      std::printf("| %s | FAILED |||||||||||\n", c.c_str());
      rc = 1;
      continue;
    }
    const double V = kv["vertices"], T = kv["triangles"];
    const double mesh_bytes = 12 * kv["vertices_out"] + 12 * kv["triangles_out"];
    std::printf("| %s | %.0f | %.0f | %.0f | %.3f | %.2f (%.2f) | %.2f | %.0f | %.2f (%.2f) | %.2f | %.0f | %.2f | "
                "%.0f, %.0f |\n",
                c.c_str(), V, T, kv["bytes"], 8 * kv["bytes"] / V, kv["encode_seconds"], kv["encode_cpu_seconds"],
                T / kv["encode_seconds"] / 1e6, kv["encode_peak_bytes"] / 1e6, kv["decode_seconds"],
                kv["decode_cpu_seconds"],
                T / kv["decode_seconds"] / 1e6, kv["decode_peak_bytes"] / 1e6, kv["decode_peak_bytes"] / mesh_bytes,
                kv["vertices_out"], kv["triangles_out"]);
    std::fflush(stdout);
    if (csv)
      csv << c << ',' << opt.bits << ',' << opt.scale << ',' << V << ',' << T << ',' << kv["bytes"] << ','
          << 8 * kv["bytes"] / V << ',' << kv["encode_seconds"] << ',' << kv["encode_peak_bytes"] << ','
          << kv["decode_seconds"] << ',' << kv["decode_peak_bytes"] << ',' << kv["decode_peak_bytes"] / mesh_bytes
          << ',' << kv["vertices_out"] << ',' << kv["triangles_out"] << ',' << kv["process_peak_bytes"] << ','
          << kv["encode_cpu_seconds"] << ',' << kv["decode_cpu_seconds"] << '\n';
  }
  return rc;
}

// ------------------------------------------------------------------------------------------------------------
int run_corpus(const Options& opt) {
  std::vector<std::string> files;
  for (auto& e : fs::directory_iterator(opt.dir)) {
    const std::string ext = e.path().extension().string();
    if (ext != ".off" && ext != ".obj" && ext != ".ply" && ext != ".stl") continue;
    const std::string stem = e.path().stem().string();
    if (!opt.meshes.empty() && std::find(opt.meshes.begin(), opt.meshes.end(), stem) == opt.meshes.end()) continue;
    files.push_back(e.path().string());
  }
  std::sort(files.begin(), files.end());
  if (files.empty()) {
    std::fprintf(stderr, "bench_codecs: %s: no meshes\n", opt.dir.c_str());
    return 1;
  }
  const std::vector<std::string> codecs = opt.codecs.empty() ? all_codec_names() : opt.codecs;
  std::string work = opt.work;
  if (work.empty()) work = (fs::temp_directory_path() / ("bench_codecs." + std::to_string(getpid()))).string();
  fs::create_directories(work);

  std::vector<Row> rows;
  for (auto& file : files) {
    Input in;
    in.name = fs::path(file).stem().string();
    tessera::Mesh m;
    std::string err;
    if (!load_mesh(file, m, err)) {
      std::fprintf(stderr, "bench_codecs: %s: %s\n", file.c_str(), err.c_str());
      return 1;
    }
    make_input(in, std::move(m), opt.bits);
    const double H = valence_entropy(in);
    if (auto topo = tessera::analyze_topology(in.mesh); topo.ok() && std::abs(topo->valence_entropy - H) > 1e-9)
      std::fprintf(stderr, "bench_codecs: %s: valence entropy %.6f differs from analyze_topology's %.6f\n",
                   in.name.c_str(), H, topo->valence_entropy);
    const NearestGrid grid(in);
    const GridIds ids = grid_ids(in, opt.bits);
    std::fprintf(stderr, "%s: V=%zu T=%zu\n", in.name.c_str(), in.V(), in.T());
    for (auto& cname : codecs) {
      auto codec = make_codec(cname);
      Row r;
      r.mesh = in.name;
      r.codec = cname;
      r.V = in.V();
      r.T = in.T();
      r.valence_H = H;
      r.step = in.step;
      if (!codec) {
        r.error = "unknown codec";
        rows.push_back(r);
        continue;
      }
      codec->prepare(in, opt.bits);
      std::string bytes, err2;
      const Times te = best_time(opt.timing, [&] { return codec->encode(in, opt.bits, bytes, err2); });
      r.enc_s = te.wall;
      r.enc_cpu = te.cpu;
      if (r.enc_s < 0) {
        r.error = "encode: " + err2;
        std::fprintf(stderr, "  %s: %s\n", cname.c_str(), r.error.c_str());
        rows.push_back(r);
        continue;
      }
      r.bytes = bytes.size();
      r.conn_bits = codec->connectivity_bits();
      r.geom_bits = codec->geometry_bits();
      std::unique_ptr<Decoded> keep, fresh;
      const Times td = best_time(
          opt.timing,
          [&] {
            fresh = codec->decode(bytes, err2);
            return fresh != nullptr;
          },
          [&] { keep = std::move(fresh); });  // the previous result is destroyed here, untimed
      r.dec_s = td.wall;
      r.dec_cpu = td.cpu;
      if (r.dec_s < 0 || !keep) {
        r.error = "decode: " + err2;
        std::fprintf(stderr, "  %s: %s\n", cname.c_str(), r.error.c_str());
        rows.push_back(r);
        continue;
      }
      Flat f;
      keep->to_flat(f);
      keep.reset();
      r.Vout = f.pos.size() / 3;
      r.Tout = f.tri.size() / 3;
      r.acc = measure_accuracy(in, grid, ids, f);
      codec->release();
      if (opt.mem) {
        std::string safe = cname;
        std::replace(safe.begin(), safe.end(), '+', '_');
        const std::string path = (fs::path(work) / (in.name + "." + safe + ".bin")).string();
        if (write_bytes(path, bytes)) {
          const std::string out = run_child({"--mem-child", cname, path});
          unsigned long long peak = 0;
          if (std::sscanf(out.c_str(), "%llu", &peak) == 1) r.mem_peak = std::int64_t(peak);
        }
      }
      r.ok = true;
      std::fprintf(stderr, "  %-13s %8llu B  %6.3f b/v  enc %7.2f  dec %7.2f Mtri/s  err %.3f steps  tri %.4f\n",
                   cname.c_str(), (unsigned long long)r.bytes, r.bpv(), double(r.T) / r.enc_s / 1e6,
                   double(r.T) / r.dec_s / 1e6, r.acc.max_err / r.step, r.acc.tri_match);
      rows.push_back(r);
    }
  }
  if (opt.work.empty()) fs::remove_all(work);
  print_and_write(opt, rows, codecs);
  return 0;
}

[[noreturn]] void usage(int rc) {
  std::fprintf(rc ? stderr : stdout,
               "usage: bench_codecs [DIR] [--bits Q] [--csv FILE] [--codecs a,b] [--meshes a,b]\n"
               "                    [--min-time S] [--min-runs N] [--clock wall|cpu] [--no-mem] [--work DIR]\n"
               "                    [--scale LEVELS [--scale-codecs a,b] [--scale-csv FILE] [--scale-mesh NAME]]\n"
               "codecs:");
  for (auto& c : all_codec_names()) std::fprintf(rc ? stderr : stdout, " %s", c.c_str());
  std::fprintf(rc ? stderr : stdout, "\n");
  std::exit(rc);
}

}  // namespace

int main(int argc, char** argv) {
  Options opt;
  std::string mem_codec, mem_file, scale_child_codec;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) usage(2);
      return argv[++i];
    };
    if (a == "--bits") opt.bits = std::atoi(next().c_str());
    else if (a == "--csv") opt.csv = next();
    else if (a == "--codecs") opt.codecs = split(next(), ',');
    else if (a == "--meshes") opt.meshes = split(next(), ',');
    else if (a == "--min-time") opt.timing.min_time = std::atof(next().c_str());
    else if (a == "--min-runs") opt.timing.min_runs = std::atoi(next().c_str());
    else if (a == "--no-mem") opt.mem = false;
    else if (a == "--clock") {
      const std::string c = next();
      if (c != "cpu" && c != "wall") usage(2);
      opt.cpu_clock = c == "cpu";
    }
    else if (a == "--work") opt.work = next();
    else if (a == "--scale") opt.scale = std::atoi(next().c_str());
    else if (a == "--scale-codecs") opt.scale_codecs = split(next(), ',');
    else if (a == "--scale-csv") opt.scale_csv = next();
    else if (a == "--scale-mesh") opt.scale_mesh = next();
    else if (a == "--mem-child") {
      mem_codec = next();
      mem_file = next();
    } else if (a == "--scale-child") scale_child_codec = next();
    else if (a == "-h" || a == "--help") usage(0);
    else if (!a.empty() && a[0] == '-') usage(2);
    else opt.dir = a;
  }
  if (opt.bits < 1 || opt.bits > 24) usage(2);
  if (!mem_codec.empty()) return mem_child(mem_codec, mem_file);
  if (!scale_child_codec.empty()) return scale_child(opt, scale_child_codec);
  if (opt.scale > 0) return run_scale(opt);
  return run_corpus(opt);
}
