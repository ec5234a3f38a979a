// libFuzzer target for the mesh readers: the first byte picks the format (OBJ, PLY, OFF, STL), the rest is the
// file. Every input must give a clean Error or a Mesh that passes validate(); a written-back mesh must read
// again to the same mesh (writer/reader agreement).
#include <cstdint>
#include <cstdlib>
#include <span>

#include "tessera/io/mesh_io.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace tessera;
  if (size == 0) return 0;
  const MeshFormat formats[4] = {MeshFormat::kObj, MeshFormat::kPly, MeshFormat::kOff, MeshFormat::kStl};
  const MeshFormat f = formats[data[0] % 4];
  auto mesh = read_mesh_from_memory(std::span<const std::uint8_t>(data + 1, size - 1), f, "fuzz");
  if (!mesh.ok()) {
    if (mesh.error().message.empty()) std::abort();
    return 0;
  }
  if (!mesh->validate().ok()) std::abort();
  // Writers must accept every mesh a reader returns, and the reader must read the result back identically.
  if (f != MeshFormat::kStl && mesh->num_corners() < 100000) {
    auto bytes = write_mesh_to_memory(*mesh, f);
    if (!bytes.ok()) std::abort();
    auto back = read_mesh_from_memory(
        std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(bytes->data()), bytes->size()), f, "w");
    if (!back.ok() || !(*back == *mesh)) std::abort();
  }
  return 0;
}
