// The fast codec's shared pieces: the models both sides must update identically, the integer binarisations and
// the two passes the encoder reuses from the decoder (connectivity decoding, geometry prediction).
#pragma once

#include <array>
#include <atomic>
#include <functional>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <thread>
#include <vector>

#include "tessera/codec/fast/fast.h"
#include "tessera/core/mesh.h"
#include "tessera/entropy/rans.h"

namespace tessera::codec::fast {

enum Symbol : std::uint32_t { kC = 0, kL = 1, kR = 2, kE = 3, kS = 4, kM = 5 };
constexpr std::uint32_t kNone = 0xFFFFFFFFu;
constexpr std::uint32_t kDummy = 0xFFFFFFFEu;  // final-id placeholder of a hole's dummy vertex

inline int bit_length(std::uint32_t v) { return v == 0 ? 0 : 32 - __builtin_clz(v); }
// One step of the pipelined passes' short waits, the `spins`-th of a wait: a pause instruction for the first 64,
// then a yield (a futex wake-up can take longer on a loaded machine than what is waited for).
inline void cpu_pause() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#endif
}
inline void spin_wait_step(int spins) {
  if (spins < 64) {
    cpu_pause();
  } else {
    std::this_thread::yield();
  }
}
inline std::uint32_t next_c(std::uint32_t c) { return c % 3 == 2 ? c - 2 : c + 1; }
inline std::uint32_t prev_c(std::uint32_t c) { return c % 3 == 0 ? c + 2 : c - 1; }

// Offsets, stack indices: Exp-Golomb, the bit length of j + 1 as a symbol (0..32 -> 1..33) and the bits below
// its leading one raw.
using LengthModel = entropy::RansModel<33>;
inline void put_uint(entropy::RansEncoder<>& enc, entropy::BitWriter& raw, LengthModel& m, std::uint32_t j) {
  const std::uint64_t u = static_cast<std::uint64_t>(j) + 1;
  const int k = u >> 32 ? 33 : bit_length(static_cast<std::uint32_t>(u));
  enc.put(m, static_cast<std::uint32_t>(k - 1));
  if (k > 1) {
    const int low = k - 1;
    if (low > 32) raw.put(static_cast<std::uint32_t>(u), 32);
    else raw.put(static_cast<std::uint32_t>(u & ((std::uint64_t{1} << low) - 1)), low);
  }
}
// The inverse, saturating at 2^32 - 1 (callers bound-check it).
__attribute__((always_inline)) inline std::uint64_t get_uint(entropy::RansDecoder<>& dec, entropy::BitReader& raw, LengthModel& m) {
  const int k = static_cast<int>(dec.get(m)) + 1;
  if (k == 1) return 0;
  const int low = k - 1;
  const std::uint64_t bits = low >= 32 ? raw.get(32) : raw.get(low);
  const std::uint64_t u = (std::uint64_t{1} << low) | bits;
  return u - 1;
}

// Connectivity models: the symbol in the context of the previous one, the flags, the offsets by loop size.
struct ConnModels {
  // The symbol's context: the previous symbol x the triangles already decoded at the gate's end vertex b
  // (<= 3, 4, 5, >= 6; a hole's dummy vertex apart): a vertex whose fan is nearly done makes R (and E) likely.
  static constexpr int kDoneClasses = 5;
  // Classes by table: index 256 stands for a dummy vertex.
  static constexpr std::array<std::uint8_t, 257> kClassA = [] {
    std::array<std::uint8_t, 257> t{};
    for (int d = 0; d < 256; ++d) t[d] = static_cast<std::uint8_t>((d <= 2 ? 0 : d <= 4 ? 1 : 2) * kDoneClasses);
    t[256] = 0;
    return t;
  }();
  static constexpr std::array<std::uint8_t, 257> kClassB = [] {
    std::array<std::uint8_t, 257> t{};
    for (int d = 0; d < 256; ++d) t[d] = static_cast<std::uint8_t>(d <= 3 ? 0 : std::min(d, 6) - 3);
    t[256] = 4;
    return t;
  }();
  __attribute__((always_inline)) static std::uint32_t sym_context(std::uint32_t last, std::uint32_t a, std::uint32_t b,
                                                                  const std::uint8_t* done) {
    const std::uint32_t da = a == kDummy ? 256u : done[a], db = b == kDummy ? 256u : done[b];
    return last * (3 * kDoneClasses) + kClassA[da] + kClassB[db];
  }
  struct SymModel : entropy::RansModel<6, 9> {
    SymModel() : RansModel(Deferred{}) {}
  };
  struct OffsetModel : LengthModel {
    OffsetModel() : LengthModel(Deferred{}) {}
  };
  SymModel sym[6 * 3 * kDoneClasses];  // 512-slot tables: 90 of them stay in L2
  entropy::RansModel<2> hole, glue, dir;
  OffsetModel offset[5];
  LengthModel stack_index;
  // Every model starts flat over its whole alphabet (init(K)); the 90 symbol models and the offset models are
  // copies of one built model (a copy is a few vector moves, a build six table fills).
  ConnModels() {
    sym[0].init(6);
    for (std::size_t i = 1; i < std::size(sym); ++i) sym[i] = sym[0];
    offset[0].init(33);
    for (std::size_t i = 1; i < std::size(offset); ++i) offset[i] = offset[0];
  }
  static int size_class(std::uint64_t loop_size) {
    return bit_length(static_cast<std::uint32_t>(std::min<std::uint64_t>(loop_size, 255))) / 2;
  }
};

// Decoded topology: the manifold faces in traversal order (final ids) followed by the degenerate faces, and for
// the geometry pass every vertex's parallelograms: each edge shared by two decoded faces (x, y, t) and (y, x, o)
// gives a parallelogram x + y - o for the later vertex t = max(t, o) when x, y, o < t, recorded when the second
// face is linked; a vertex keeps its first kMaxPg (76 % of the bunny's vertices have at most 2; keeping 3 saved
// 0.84 % of the corpus bytes but raised the decode peak from 1.90x to 2.23x the mesh on the bunny). A record is
// the corner of o in the face (x, y, o) (its other two corners are x and y, in either order: x + y - o is
// symmetric), so 4 bytes instead of the three ids' 12 (decode peak of the bunny 1.93x -> 1.49x the mesh on one
// thread). `anchor` is an older neighbour for vertices without any. The per-vertex arrays are filled as vertices
// are created (uninitialised storage: no clearing pass over them).
constexpr int kMaxPg = 2;
struct Connectivity {
  std::vector<VertexId> corners;
  std::unique_ptr<std::uint32_t[]> pg;        // per final vertex: kMaxPg corners (of o, see above)
  std::unique_ptr<std::uint8_t[]> pg_count;   // per final vertex
  std::unique_ptr<std::uint32_t[]> anchor;    // per final vertex: an older neighbour or kNone
  std::uint64_t num_vertices = 0;             // including isolated vertices (they come last)
  std::uint64_t isolated = 0;
  std::uint64_t manifold_faces = 0;
};
// The arrays a geometry pass reads (stable while the connectivity pass runs; a record's face is written before
// the record).
struct PgView {
  const std::uint32_t* pg = nullptr;
  const std::uint8_t* count = nullptr;
  const std::uint32_t* anchor = nullptr;
  const VertexId* corners = nullptr;
};
inline PgView view(const Connectivity& c) { return {c.pg.get(), c.pg_count.get(), c.anchor.get(), c.corners.data()}; }
// Pipelining (decode with two threads): the connectivity pass publishes its frontier (the vertices below it have
// their slots closed: finished, or 2048 vertices older than the newest; a parallelogram for a vertex below the
// frontier is not recorded, on both sides) in `frontier`, the vertex count at its successful end, kAborted on
// failure; `started` runs once the per-vertex arrays exist, before the traversal.
constexpr std::uint64_t kAborted = ~std::uint64_t{0};
struct Pipeline {
  std::atomic<std::uint64_t>* frontier = nullptr;
  std::function<void(const Connectivity&)> started;
};
// Fills `out` (owned by the caller, so that with a pipeline its arrays outlive the geometry thread whatever the
// outcome).
Status decode_connectivity(std::span<const std::uint8_t> bytes, const Limits& limits, Connectivity& out,
                           const Pipeline* pipe = nullptr);

// Section framing: LEB128 size of the rANS part, the rANS part, the raw bits to the end.
struct Framed {
  std::span<const std::uint8_t> prefix;  // the varints before the size (connectivity counts)
  std::span<const std::uint8_t> rans, raw;
};

// Geometry: position codes in final-id order over `c` (encode_positions / decode_positions, fast_geometry.cpp).
std::string encode_positions(const Connectivity& c, std::span<const std::array<std::int32_t, 3>> q, int bits);
// The decoder writes each code's int32 bit pattern into the float slots of `out` (dequantized in place after);
// with `frontier` it decodes vertex v only once the published frontier exceeds v (and stops on kAborted).
Status decode_positions(PgView c, std::span<const std::uint8_t> bytes, int bits, std::span<Vec3f> out,
                        const std::atomic<std::uint64_t>* frontier = nullptr);

}  // namespace tessera::codec::fast
