// Result<T> / Error: the error channel at every library boundary (no exceptions cross the API).
#pragma once

#include <cassert>
#include <string>
#include <utility>
#include <variant>

namespace tessera {

enum class ErrorCode {
  kIo,            // the file could not be opened, read, written or renamed
  kParse,         // the input is not valid for its format (message says where and what was expected)
  kUnsupported,   // valid input that this build does not handle
  kInvalidInput,  // structurally valid but semantically unusable (NaN, out-of-range index, empty mesh, ...)
  kCorrupt,       // a compressed stream fails a check (checksum, bound, impossible count)
  kTruncated,     // a stream ends before its declared content
  kLimit,         // a resource bound would be exceeded (size, count, memory)
  kInternal,      // a bug: an invariant failed that the caller cannot fix
};

const char* to_string(ErrorCode code);

struct Error {
  ErrorCode code = ErrorCode::kInternal;
  std::string message;
};

// Holds either a value or an Error. Cheap to move; check ok() before value().
template <class T>
class [[nodiscard]] Result {
 public:
  Result(T value) : v_(std::move(value)) {}             // NOLINT: implicit on purpose
  Result(Error error) : v_(std::move(error)) {}         // NOLINT
  bool ok() const { return v_.index() == 0; }
  explicit operator bool() const { return ok(); }
  T& value() & { assert(ok()); return std::get<0>(v_); }
  const T& value() const& { assert(ok()); return std::get<0>(v_); }
  T&& value() && { assert(ok()); return std::get<0>(std::move(v_)); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }
  const Error& error() const { assert(!ok()); return std::get<1>(v_); }
  Error&& take_error() { assert(!ok()); return std::get<1>(std::move(v_)); }

 private:
  std::variant<T, Error> v_;
};

// Result<void>: success or an Error.
template <>
class [[nodiscard]] Result<void> {
 public:
  Result() = default;
  Result(Error error) : err_(std::move(error)), failed_(true) {}  // NOLINT
  bool ok() const { return !failed_; }
  explicit operator bool() const { return ok(); }
  const Error& error() const { assert(failed_); return err_; }
  Error&& take_error() { assert(failed_); return std::move(err_); }

 private:
  Error err_;
  bool failed_ = false;
};

using Status = Result<void>;

inline Error make_error(ErrorCode code, std::string message) { return Error{code, std::move(message)}; }

}  // namespace tessera

// Propagate an error from an expression yielding Result<...>.
#define TESSERA_TRY(expr)                                     \
  do {                                                        \
    auto&& tessera_try_r_ = (expr);                           \
    if (!tessera_try_r_.ok()) return tessera_try_r_.take_error(); \
  } while (0)
