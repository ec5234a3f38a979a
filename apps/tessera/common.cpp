// CLI helpers: error line, terminal detection, JSON writer.
#include "common.h"

#include <unistd.h>

#include <cmath>
#include <fmt/format.h>

namespace tessera::cli {

int fail(std::string_view what, std::string_view message) {
  if (what.empty())
    std::fprintf(stderr, "tessera: %.*s\n", static_cast<int>(message.size()), message.data());
  else
    std::fprintf(stderr, "tessera: %.*s: %.*s\n", static_cast<int>(what.size()), what.data(),
                 static_cast<int>(message.size()), message.data());
  return 1;
}

bool stderr_is_tty() { return ::isatty(2) == 1; }

std::string json_escape(std::string_view s) {
  std::string o;
  o.reserve(s.size() + 2);
  for (char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    switch (c) {
      case '"': o += "\\\""; break;
      case '\\': o += "\\\\"; break;
      case '\n': o += "\\n"; break;
      case '\r': o += "\\r"; break;
      case '\t': o += "\\t"; break;
      default:
        if (c < 0x20) o += fmt::format("\\u{:04x}", c);
        else o += ch;
    }
  }
  return o;
}

void Json::newline() {
  if (!pretty_) return;
  out_ += '\n';
  out_.append(2 * first_.size(), ' ');
}

void Json::prefix(std::string_view key) {
  if (!first_.empty()) {
    if (!first_.back()) out_ += ',';
    first_.back() = false;
    newline();
  }
  if (!key.empty()) {
    out_ += '"';
    out_ += json_escape(key);
    out_ += pretty_ ? "\": " : "\":";
  }
}

Json& Json::begin_object(std::string_view key) {
  prefix(key);
  out_ += '{';
  first_.push_back(true);
  return *this;
}
Json& Json::end_object() {
  const bool empty = first_.back();
  first_.pop_back();
  if (!empty) newline();
  out_ += '}';
  if (first_.empty()) out_ += '\n';
  return *this;
}
Json& Json::begin_array(std::string_view key) {
  prefix(key);
  out_ += '[';
  first_.push_back(true);
  return *this;
}
Json& Json::end_array() {
  const bool empty = first_.back();
  first_.pop_back();
  if (!empty) newline();
  out_ += ']';
  if (first_.empty()) out_ += '\n';
  return *this;
}
Json& Json::value(std::string_view key, double v) {
  prefix(key);
  if (std::isfinite(v)) out_ += fmt::format("{}", v);  // shortest round-trip form
  else out_ += "null";
  return *this;
}
Json& Json::value(std::string_view key, long long v) {
  prefix(key);
  out_ += fmt::format("{}", v);
  return *this;
}
Json& Json::value(std::string_view key, unsigned long long v) {
  prefix(key);
  out_ += fmt::format("{}", v);
  return *this;
}
Json& Json::value(std::string_view key, bool v) {
  prefix(key);
  out_ += v ? "true" : "false";
  return *this;
}
Json& Json::value(std::string_view key, std::string_view v) {
  prefix(key);
  out_ += '"';
  out_ += json_escape(v);
  out_ += '"';
  return *this;
}
Json& Json::null(std::string_view key) {
  prefix(key);
  out_ += "null";
  return *this;
}

}  // namespace tessera::cli
