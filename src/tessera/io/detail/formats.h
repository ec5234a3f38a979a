// Private per-format entry points behind read_mesh_from_memory / write_mesh_to_memory (mesh_io.cpp dispatches).
// Readers get the whole file; `name` is used in error messages only. Writers append to `out` and may assume
// mesh.validate() succeeded.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "tessera/core/mesh.h"
#include "tessera/core/result.h"

namespace tessera::io::detail {

Result<Mesh> read_obj(std::span<const std::uint8_t> bytes, std::string_view name);
Result<Mesh> read_ply(std::span<const std::uint8_t> bytes, std::string_view name);
Result<Mesh> read_off(std::span<const std::uint8_t> bytes, std::string_view name);
Result<Mesh> read_stl(std::span<const std::uint8_t> bytes, std::string_view name);

void write_obj(const Mesh& mesh, std::string& out);
void write_ply(const Mesh& mesh, bool ascii, std::string& out);
void write_off(const Mesh& mesh, std::string& out);
void write_stl(const Mesh& mesh, bool ascii, std::string& out);

}  // namespace tessera::io::detail
