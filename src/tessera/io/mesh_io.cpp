// Mesh file I/O front end: format dispatch, whole-file reading (mmap for regular files) and atomic writes.
//
// Atomic output follows the usual POSIX recipe (write a uniquely named temporary in the target's directory with
// O_CREAT|O_EXCL, fsync, rename(2) over the target; unlink the temporary on any failure), so a reader never
// sees a half-written file and a failed command leaves nothing behind. Input is read whole: regular files are
// memory-mapped read-only (no copy), pipes and stdin are read in chunks, both bounded by max_bytes.
#include "tessera/io/mesh_io.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <functional>
#include <thread>

#include <fmt/format.h>

#include "tessera/io/detail/formats.h"

namespace tessera {
namespace {

std::string errno_text(int e) { return std::strerror(e); }

std::string lower(std::string_view s) {
  std::string o(s);
  for (char& c : o)
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  return o;
}

std::string display_name(const std::string& path) { return path == "-" ? std::string("<stdin>") : path; }

// Reads all of fd (not necessarily a regular file) into out, refusing more than max_bytes. size_hint is the
// expected size (0 when unknown), so a regular file is read with one allocation.
Status read_fd(int fd, const std::string& name, std::uint64_t max_bytes, std::string& out, std::size_t size_hint) {
  out.clear();
  out.resize(std::max<std::size_t>(size_hint + 1, 65536));
  std::size_t have = 0;
  for (;;) {
    if (have == out.size()) out.resize(2 * out.size());
    const ssize_t r = ::read(fd, out.data() + have, out.size() - have);
    if (r < 0) {
      if (errno == EINTR) continue;
      const int e = errno;
      out.clear();
      return make_error(ErrorCode::kIo, fmt::format("{}: cannot read: {}", name, errno_text(e)));
    }
    if (r == 0) break;
    have += static_cast<std::size_t>(r);
    if (have > max_bytes) {
      out.clear();
      return make_error(ErrorCode::kLimit, fmt::format("{}: larger than the limit of {} bytes", name, max_bytes));
    }
  }
  out.resize(have);
  return {};
}

// An open input file: either a read-only mapping or an owned buffer.
class InputFile {
 public:
  InputFile() = default;
  InputFile(const InputFile&) = delete;
  InputFile& operator=(const InputFile&) = delete;
  ~InputFile() {
    if (map_ != nullptr) ::munmap(map_, map_size_);
  }

  Status open(const std::string& path, std::uint64_t max_bytes, bool allow_map) {
    const std::string name = display_name(path);
    if (path == "-") return read_fd(0, name, max_bytes, buf_, 0);
    int fd;
    do fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    while (fd < 0 && errno == EINTR);
    if (fd < 0) return make_error(ErrorCode::kIo, fmt::format("{}: cannot open: {}", name, errno_text(errno)));
    struct stat st {};
    if (::fstat(fd, &st) != 0) {
      const int e = errno;
      ::close(fd);
      return make_error(ErrorCode::kIo, fmt::format("{}: cannot stat: {}", name, errno_text(e)));
    }
    if (S_ISDIR(st.st_mode)) {
      ::close(fd);
      return make_error(ErrorCode::kIo, fmt::format("{}: is a directory", name));
    }
    std::size_t hint = 0;
    if (S_ISREG(st.st_mode)) {
      const auto size = static_cast<std::uint64_t>(st.st_size);
      if (size > max_bytes) {
        ::close(fd);
        return make_error(ErrorCode::kLimit, fmt::format("{}: {} bytes is larger than the limit of {} bytes", name,
                                                         size, max_bytes));
      }
      if (allow_map && size > 0) {
        void* m = ::mmap(nullptr, size, PROT_READ, MAP_PRIVATE, fd, 0);
        if (m != MAP_FAILED) {
          ::madvise(m, size, MADV_SEQUENTIAL);
          map_ = m;
          map_size_ = size;
          ::close(fd);
          return {};
        }
      }
      hint = static_cast<std::size_t>(size);
    }
    Status s = read_fd(fd, name, max_bytes, buf_, hint);
    ::close(fd);
    return s;
  }
  std::span<const std::uint8_t> bytes() const {
    if (map_ != nullptr) return {static_cast<const std::uint8_t*>(map_), map_size_};
    return {reinterpret_cast<const std::uint8_t*>(buf_.data()), buf_.size()};
  }
  std::string take_string() {
    if (map_ != nullptr) return std::string(static_cast<const char*>(map_), map_size_);
    return std::move(buf_);
  }

 private:
  void* map_ = nullptr;
  std::size_t map_size_ = 0;
  std::string buf_;
};

Status write_all(int fd, std::string_view bytes, const std::string& name) {
  const char* p = bytes.data();
  std::size_t left = bytes.size();
  while (left > 0) {
    const ssize_t w = ::write(fd, p, std::min<std::size_t>(left, 1u << 30));
    if (w < 0) {
      if (errno == EINTR) continue;
      return make_error(ErrorCode::kIo, fmt::format("{}: cannot write: {}", name, errno_text(errno)));
    }
    p += w;
    left -= static_cast<std::size_t>(w);
  }
  return {};
}

}  // namespace

const char* to_string(MeshFormat f) {
  switch (f) {
    case MeshFormat::kObj: return "obj";
    case MeshFormat::kPly: return "ply";
    case MeshFormat::kOff: return "off";
    case MeshFormat::kStl: return "stl";
  }
  return "unknown";
}

Result<MeshFormat> format_from_path(std::string_view path) {
  const std::size_t slash = path.find_last_of('/');
  const std::string_view base = slash == std::string_view::npos ? path : path.substr(slash + 1);
  const std::size_t dot = base.find_last_of('.');
  if (dot == std::string_view::npos || dot + 1 == base.size())
    return make_error(ErrorCode::kUnsupported,
                      fmt::format("{}: no file extension to tell the format (expected .obj, .ply, .off or .stl)",
                                  path == "-" ? std::string_view("-") : path));
  const std::string ext = lower(base.substr(dot + 1));
  if (ext == "obj") return MeshFormat::kObj;
  if (ext == "ply") return MeshFormat::kPly;
  if (ext == "off") return MeshFormat::kOff;
  if (ext == "stl") return MeshFormat::kStl;
  return make_error(ErrorCode::kUnsupported,
                    fmt::format("{}: unknown mesh format '.{}' (expected .obj, .ply, .off or .stl)", path, ext));
}

Result<Mesh> read_mesh_from_memory(std::span<const std::uint8_t> bytes, MeshFormat format, std::string_view name) {
  Result<Mesh> r = make_error(ErrorCode::kInternal, "unreachable");
  switch (format) {
    case MeshFormat::kObj: r = io::detail::read_obj(bytes, name); break;
    case MeshFormat::kPly: r = io::detail::read_ply(bytes, name); break;
    case MeshFormat::kOff: r = io::detail::read_off(bytes, name); break;
    case MeshFormat::kStl: r = io::detail::read_stl(bytes, name); break;
  }
  return r;
}

Result<Mesh> read_mesh(const std::string& path, const ReadOptions& options) {
  MeshFormat format;
  if (options.format) {
    format = *options.format;
  } else {
    if (path == "-")
      return make_error(ErrorCode::kUnsupported, "<stdin>: reading stdin needs an explicit format");
    auto f = format_from_path(path);
    if (!f.ok()) return f.take_error();
    format = *f;
  }
  InputFile in;
  TESSERA_TRY(in.open(path, 1ull << 34, true));
  return read_mesh_from_memory(in.bytes(), format, display_name(path));
}

Result<std::string> write_mesh_to_memory(const Mesh& mesh, MeshFormat format, const WriteOptions& options) {
  if (Status s = mesh.validate(); !s.ok()) return s.take_error();
  std::string out;
  switch (format) {
    case MeshFormat::kObj: io::detail::write_obj(mesh, out); break;
    case MeshFormat::kPly: io::detail::write_ply(mesh, options.ply_ascii, out); break;
    case MeshFormat::kOff: io::detail::write_off(mesh, out); break;
    case MeshFormat::kStl: io::detail::write_stl(mesh, options.stl_ascii, out); break;
  }
  return out;
}

Status write_mesh(const std::string& path, const Mesh& mesh, const WriteOptions& options) {
  MeshFormat format;
  if (options.format) {
    format = *options.format;
  } else {
    if (path == "-") return make_error(ErrorCode::kUnsupported, "<stdout>: writing stdout needs an explicit format");
    auto f = format_from_path(path);
    if (!f.ok()) return f.take_error();
    format = *f;
  }
  auto bytes = write_mesh_to_memory(mesh, format, options);
  if (!bytes.ok()) {
    Error e = bytes.take_error();
    e.message = fmt::format("{}: {}", path == "-" ? "<stdout>" : path, e.message);
    return e;
  }
  return write_file_atomic(path, *bytes);
}

Status write_file_atomic(const std::string& path, std::string_view bytes) {
  if (path == "-") {
    TESSERA_TRY(write_all(1, bytes, "<stdout>"));
    return {};
  }
  if (path.empty()) return make_error(ErrorCode::kIo, "empty output path");
  // A unique temporary beside the target (same directory, so rename is atomic).
  const std::size_t slash = path.find_last_of('/');
  const std::string dir = slash == std::string::npos ? std::string() : path.substr(0, slash + 1);
  const std::string base = slash == std::string::npos ? path : path.substr(slash + 1);
  const auto seed = static_cast<std::uint64_t>(std::chrono::steady_clock::now().time_since_epoch().count()) ^
                    (static_cast<std::uint64_t>(::getpid()) << 40) ^
                    std::hash<std::thread::id>{}(std::this_thread::get_id());
  std::string tmp;
  int fd = -1;
  for (std::uint64_t attempt = 0; attempt < 64 && fd < 0; ++attempt) {
    tmp = fmt::format("{}.{}.tmp{:012x}", dir, base, (seed + attempt * 0x9E3779B97F4A7C15ull) & 0xffffffffffffull);
    fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd < 0 && errno != EEXIST && errno != EINTR) break;
  }
  if (fd < 0) return make_error(ErrorCode::kIo, fmt::format("{}: cannot create: {}", path, errno_text(errno)));
  Status s = write_all(fd, bytes, path);
  if (s.ok() && ::fsync(fd) != 0 && errno != EINVAL && errno != EROFS)
    s = make_error(ErrorCode::kIo, fmt::format("{}: cannot sync: {}", path, errno_text(errno)));
  if (::close(fd) != 0 && s.ok())
    s = make_error(ErrorCode::kIo, fmt::format("{}: cannot close: {}", path, errno_text(errno)));
  if (s.ok() && ::rename(tmp.c_str(), path.c_str()) != 0)
    s = make_error(ErrorCode::kIo, fmt::format("{}: cannot rename into place: {}", path, errno_text(errno)));
  if (!s.ok()) ::unlink(tmp.c_str());
  return s;
}

Result<std::string> read_file(const std::string& path, std::uint64_t max_bytes) {
  InputFile in;
  TESSERA_TRY(in.open(path, max_bytes, false));
  return in.take_string();
}

}  // namespace tessera
