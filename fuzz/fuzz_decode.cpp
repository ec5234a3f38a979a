// libFuzzer target for the .tess decoder. Every input is decoded twice: once as a file (the CRC-32 rejects
// nearly all mutations) and once with the checksum check off, so the fuzzer reaches the section decoders.
// A successful decode must yield a mesh that passes Mesh::validate().
#include <cstdint>
#include <cstdlib>
#include <span>

#include "tessera/codec/codec.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> bytes(data, size);
  for (bool verify : {true, false}) {
    tessera::DecodeOptions o;
    o.verify_checksum = verify;
    auto m = tessera::decode_mesh(bytes, o);
    if (m.ok() && !m->validate().ok()) std::abort();
  }
  return 0;
}
