// Reading and writing meshes: OBJ, PLY (ascii / binary LE / binary BE), OFF, STL (ascii / binary).
//
// Contract:
// - read_mesh picks the format from the extension (case-insensitive: .obj .ply .off .stl); "-" reads stdin and
//   then needs an explicit format. Faces are kept as read (n-gons are not triangulated). STL vertices are welded
//   exactly by position so topology is recovered.
// - Every parse error is an Error{kParse, "FILE:LINE: what was expected"} (or "FILE: byte N: ..." for binary).
//   Header counts are checked against the file size before anything is allocated from them.
// - Out-of-range or otherwise invalid indices and non-finite coordinates are errors (kInvalidInput), never UB.
// - write_mesh writes atomically: to a temporary file beside the target, then rename; on failure no file is
//   left behind. "-" writes to stdout. Floats are written so that they read back bit-exactly.
// Complexity: O(file size) time; memory O(mesh size).
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "tessera/core/mesh.h"
#include "tessera/core/result.h"

namespace tessera {

enum class MeshFormat { kObj, kPly, kOff, kStl };

struct ReadOptions {
  std::optional<MeshFormat> format;  // overrides the extension (required for "-")
};

struct WriteOptions {
  std::optional<MeshFormat> format;  // overrides the extension (required for "-")
  bool ply_ascii = false;            // PLY: ascii instead of binary little-endian
  bool stl_ascii = false;            // STL: ascii instead of binary
};

// Format from a path's extension; kUnsupported error for anything else.
Result<MeshFormat> format_from_path(std::string_view path);
const char* to_string(MeshFormat f);

Result<Mesh> read_mesh(const std::string& path, const ReadOptions& options = {});
// Parses an in-memory file; `name` is used in error messages only.
Result<Mesh> read_mesh_from_memory(std::span<const std::uint8_t> bytes, MeshFormat format,
                                   std::string_view name = "<memory>");

Status write_mesh(const std::string& path, const Mesh& mesh, const WriteOptions& options = {});
// Serialises to bytes in memory.
Result<std::string> write_mesh_to_memory(const Mesh& mesh, MeshFormat format, const WriteOptions& options = {});

// Atomic whole-file output used by every writer in tessera (meshes, .tess, reports): writes `bytes` to a
// temporary file next to `path`, fsyncs and renames it over `path`. "-" writes to stdout.
Status write_file_atomic(const std::string& path, std::string_view bytes);
// Reads a whole file ("-" = stdin). Refuses files larger than max_bytes (kLimit).
Result<std::string> read_file(const std::string& path, std::uint64_t max_bytes = (1ull << 34));

}  // namespace tessera
