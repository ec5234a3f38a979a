// Helpers shared by the codec tests: byte views, the codec-specific EncodeStats::extra values, the round
// trip every codec must pass (encode, decode through decode_mesh, codec::verify_round_trip), the dev-corpus loop,
// the standard awkward input, and the decoder-safety sweeps over prefixes and byte flips.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <span>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "tessera/codec/codec.h"
#include "tessera/codec/verify.h"
#include "tessera/core/generators.h"
#include "tessera/io/mesh_io.h"

namespace tessera::testing {

inline std::span<const std::uint8_t> as_bytes(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

// The value of an EncodeStats::extra key (a test failure if it is missing).
inline double extra_value(const EncodeStats& st, const char* key) {
  for (const auto& [k, v] : st.extra)
    if (k == key) return v;
  ADD_FAILURE() << "missing extra key " << key;
  return -1;
}

// Encodes with `opt`, decodes, and checks decoded == input up to the reported renumbering (orientation kept,
// every coordinate within half a step). Returns the encoder's statistics.
inline EncodeStats round_trip_with(const Mesh& in, const EncodeOptions& opt) {
  EncodeStats st;
  auto enc = encode_mesh(in, opt, &st);
  EXPECT_TRUE(enc.ok()) << (enc.ok() ? "" : enc.error().message);
  if (!enc.ok()) return st;
  EXPECT_EQ(st.bytes, enc->size());
  auto dec = decode_mesh(as_bytes(*enc));
  EXPECT_TRUE(dec.ok()) << (dec.ok() ? "" : dec.error().message);
  if (!dec.ok()) return st;
  auto check = codec::verify_round_trip(in, *dec, st.decoded_to_input, st.bits);
  EXPECT_TRUE(check.ok()) << (check.ok() ? "" : check.error().message);
  if (check.ok()) {
    EXPECT_LE(st.max_error, check->tolerance);
  }
  return st;
}

inline EncodeOptions codec_options(CodecId codec, int bits = 12) {
  EncodeOptions opt;
  opt.codec = codec;
  opt.bits = bits;
  return opt;
}

// True in the ASan/UBSan and TSan runs of `make test` (they set TESSERA_SANITIZER_BUILD).
inline bool sanitizer_build() { return std::getenv("TESSERA_SANITIZER_BUILD") != nullptr; }

// The dev corpus's .off files, sorted by name; empty when the corpus was not extracted.
inline std::vector<std::filesystem::path> corpus_paths() {
  std::vector<std::filesystem::path> out;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(TESSERA_DATA_DIR, ec))
    if (e.path().extension() == ".off") out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

// Reads every corpus mesh and calls fn(mesh) or fn(mesh, file name) under a SCOPED_TRACE of the file name. Under the sanitizers,
// meshes of more than `sanitizer_max_faces` faces are left out (0: none). Returns how many meshes fn saw; a
// mesh that does not read is a test failure.
template <class F>
int for_each_corpus_mesh(F&& fn, std::size_t sanitizer_max_faces = 10000) {
  int seen = 0;
  for (const auto& path : corpus_paths()) {
    auto m = read_mesh(path.string());
    EXPECT_TRUE(m.ok()) << path << ": " << (m.ok() ? "" : m.error().message);
    if (!m.ok()) continue;
    if (sanitizer_max_faces && sanitizer_build() && m->num_faces() > sanitizer_max_faces) continue;
    const std::string name = path.filename().string();
    SCOPED_TRACE(name);
    if constexpr (std::is_invocable_v<F&, const Mesh&, const std::string&>) {
      fn(std::as_const(*m), name);
    } else {
      fn(std::as_const(*m));
    }
    ++seen;
  }
  return seen;
}

// A 7 x 5 grid with what real files contain: a degenerate face with two equal corners, one with three, a
// duplicate and a flipped duplicate of face 5, and an unreferenced vertex.
inline Mesh awkward_grid_mesh() {
  Mesh m = gen::grid(7, 5);
  m.add_triangle(0u, 0u, 1u);
  m.add_triangle(2u, 2u, 2u);
  const auto t = m.triangle(FaceId(5));
  m.add_triangle(t[0], t[1], t[2]);
  m.add_triangle(t[1], t[0], t[2]);
  m.add_vertex({3, 3, 3});
  return m;
}

// Every proper prefix of `stream` must fail to decode through decode_mesh; decoded without the checksum (so the
// cut reaches the section decoders) it must be a clean error or a valid mesh.
inline void expect_prefixes_rejected(const std::string& stream) {
  DecodeOptions no_crc;
  no_crc.verify_checksum = false;
  for (std::size_t n = 0; n < stream.size(); ++n) {
    const auto prefix = as_bytes(stream).subspan(0, n);
    EXPECT_FALSE(decode_mesh(prefix).ok()) << "prefix of " << n << " bytes";
    auto r = decode_mesh(prefix, no_crc);
    if (r.ok()) {
      EXPECT_TRUE(r->validate().ok()) << "prefix of " << n << " bytes";
    }
  }
}

// `trials` copies of `stream`, each with 1..max_flips random bit flips, decoded without the checksum (so the
// damage reaches the section decoders): each is a clean error or a valid mesh, never a crash or a hang.
inline void expect_flips_handled(const std::string& stream, int trials, unsigned seed, int max_flips = 1) {
  ASSERT_FALSE(stream.empty());
  std::mt19937 rng(seed);
  DecodeOptions no_crc;
  no_crc.verify_checksum = false;
  for (int i = 0; i < trials; ++i) {
    std::string b = stream;
    const int flips = max_flips <= 1 ? 1 : 1 + static_cast<int>(rng() % static_cast<unsigned>(max_flips));
    for (int k = 0; k < flips; ++k) b[rng() % b.size()] ^= static_cast<char>(1u << (rng() % 8));
    auto r = decode_mesh(as_bytes(b), no_crc);
    if (r.ok()) {
      EXPECT_TRUE(r->validate().ok()) << "trial " << i;
    }
  }
}

}  // namespace tessera::testing
