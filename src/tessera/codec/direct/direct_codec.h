// The seeds' direct connectivity coders as .tess codecs (`--codec strips`, `--codec gtm`, `--codec shelling`): their connectivity
// stream, then the single-rate codec's quantized multi-parallelogram geometry (codec/prediction.h) over the
// decoded triangles. Sections: connectivity (the coder's stream) and geometry; no meta section.
//
// Contract: encode takes a validated all-triangle mesh and the fitted quantizer; the decoded mesh has the input's
// faces (orientation kept) in the coder's order, non-degenerate ones first, and vertices numbered by first use,
// unreferenced ones last (final_to_input gives the renumbering). decode never trusts the streams: counts must
// match the container header, every failure is kCorrupt / kTruncated / kLimit naming the section. O(V + F).
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "tessera/codec/quantization.h"
#include "tessera/core/mesh.h"
#include "tessera/core/result.h"

namespace tessera::codec::direct {

enum class Method : std::uint8_t { kStrips, kGtm, kShelling };

struct Streams {
  std::string connectivity, geometry;
  std::vector<std::uint32_t> final_to_input;
  std::vector<std::pair<std::string, double>> extra;  // coder-specific figures for EncodeStats::extra
};

Result<Streams> encode(const Mesh& mesh, const Quantizer& quant, Method method);
Result<Mesh> decode(std::span<const std::uint8_t> connectivity, std::span<const std::uint8_t> geometry,
                    const Quantizer& quant, std::uint64_t num_vertices, std::uint64_t num_faces, Method method);

}  // namespace tessera::codec::direct
