// Helpers shared by the codec tests: byte views, the codec-specific EncodeStats::extra values, and the round
// trip every codec must pass (encode, decode through decode_mesh, codec::verify_round_trip).
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <span>
#include <string>

#include "tessera/codec/codec.h"
#include "tessera/codec/verify.h"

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

}  // namespace tessera::testing
