// I/O speed: writes a >= 1M-face mesh (icosphere level 8: 655,362 vertices, 1,310,720 triangles) in every
// format to a temporary directory with write_mesh (atomic: temp file, fsync, rename), reads it back with
// read_mesh (mmap + parse), checks the result, and prints a markdown table (best of 3 runs, one core; wall
// clock, plus the read's CPU time for a figure that does not depend on what else runs on the machine).
//
// Usage: bench_io [LEVEL] [DIR]   (defaults: 8, /tmp)
#include <unistd.h>

#include <chrono>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "tessera/core/generators.h"
#include "tessera/io/mesh_io.h"

using namespace tessera;

namespace {

double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
// CPU time of this process (user + system, so page faults of the mapping count): a load-independent figure on a
// shared machine.
double cpu_now() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

struct Case {
  const char* label;
  const char* ext;
  WriteOptions options;
};

}  // namespace

int main(int argc, char** argv) {
  const int level = argc > 1 ? std::atoi(argv[1]) : 8;
  const std::filesystem::path dir =
      std::filesystem::path(argc > 2 ? argv[2] : "/tmp") / ("tessera_bench_io_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);

  const Mesh mesh = gen::icosphere(level);
  std::printf("mesh: icosphere(%d), %zu vertices, %zu faces\n\n", level, mesh.num_vertices(), mesh.num_faces());

  WriteOptions ply_ascii, stl_ascii;
  ply_ascii.ply_ascii = true;
  stl_ascii.stl_ascii = true;
  const std::vector<Case> cases = {
      {"OBJ", "obj", {}},
      {"PLY binary LE", "ply", {}},
      {"PLY ascii", "ply", ply_ascii},
      {"OFF", "off", {}},
      {"STL binary", "stl", {}},
      {"STL ascii", "stl", stl_ascii},
  };

  double load[1] = {0};
  if (getloadavg(load, 1) == 1) std::printf("load average at start: %.2f\n\n", load[0]);
  std::printf("| format | file MB | write MB/s | read MB/s | read Mfaces/s | write MB/s (CPU time) | "
              "read MB/s (CPU time) |\n");
  std::printf("|---|---:|---:|---:|---:|---:|---:|\n");
  int failures = 0;
  for (const Case& c : cases) {
    const std::string path = (dir / (std::string("bench.") + c.ext)).string();
    double best_write = 1e30, best_read = 1e30, best_read_cpu = 1e30, best_write_cpu = 1e30;
    std::size_t faces_read = 0;
    for (int run = 0; run < 3; ++run) {
      const double t0 = now(), c0 = cpu_now();
      Status s = write_mesh(path, mesh, c.options);
      const double t1 = now(), c1 = cpu_now();
      best_write_cpu = std::min(best_write_cpu, c1 - c0);
      if (!s.ok()) {
        std::fprintf(stderr, "bench_io: %s\n", s.error().message.c_str());
        return 1;
      }
      best_write = std::min(best_write, t1 - t0);
      const double t2 = now(), c2 = cpu_now();
      auto back = read_mesh(path);
      const double t3 = now(), c3 = cpu_now();
      best_read_cpu = std::min(best_read_cpu, c3 - c2);
      if (!back.ok()) {
        std::fprintf(stderr, "bench_io: %s\n", back.error().message.c_str());
        return 1;
      }
      best_read = std::min(best_read, t3 - t2);
      faces_read = back->num_faces();
      if (back->num_faces() != mesh.num_faces() || back->num_vertices() != mesh.num_vertices()) ++failures;
    }
    const double mb = static_cast<double>(std::filesystem::file_size(path)) / 1e6;
    std::printf("| %s | %.1f | %.0f | %.0f | %.2f | %.0f | %.0f |\n", c.label, mb, mb / best_write, mb / best_read,
                static_cast<double>(faces_read) / 1e6 / best_read, mb / best_write_cpu, mb / best_read_cpu);
    std::fflush(stdout);
    std::filesystem::remove(path);
  }
  std::filesystem::remove_all(dir);
  if (failures) {
    std::fprintf(stderr, "bench_io: %d read-backs did not match the written mesh\n", failures);
    return 1;
  }
  return 0;
}
