// Shared helpers for the CLI subcommands: error reporting, a small JSON writer, progress on a terminal.
#pragma once

#include <cstdio>
#include <string>
#include <string_view>
#include <vector>

#include <CLI/CLI.hpp>

#include "tessera/core/result.h"

namespace tessera::cli {

// Prints "tessera: <what>: <message>" on stderr and returns the exit code 1.
int fail(std::string_view what, std::string_view message);
inline int fail(std::string_view what, const Error& e) { return fail(what, e.message); }

// True when stderr is a terminal (progress lines are shown only then).
bool stderr_is_tty();

// Minimal streaming JSON writer (objects, arrays, numbers, strings, booleans); output is one compact line
// unless pretty is set.
class Json {
 public:
  explicit Json(bool pretty = true) : pretty_(pretty) {}
  Json& begin_object(std::string_view key = {});
  Json& end_object();
  Json& begin_array(std::string_view key = {});
  Json& end_array();
  Json& value(std::string_view key, double v);
  Json& value(std::string_view key, long long v);
  Json& value(std::string_view key, unsigned long long v);
  Json& value(std::string_view key, int v) { return value(key, static_cast<long long>(v)); }
  Json& value(std::string_view key, unsigned v) { return value(key, static_cast<unsigned long long>(v)); }
  Json& value(std::string_view key, unsigned long v) { return value(key, static_cast<unsigned long long>(v)); }
  Json& value(std::string_view key, long v) { return value(key, static_cast<long long>(v)); }
  Json& value(std::string_view key, bool v);
  Json& value(std::string_view key, std::string_view v);
  Json& value(std::string_view key, const char* v) { return value(key, std::string_view(v)); }
  Json& null(std::string_view key);
  const std::string& str() const { return out_; }

 private:
  void prefix(std::string_view key);
  void newline();
  std::string out_;
  std::vector<bool> first_;
  bool pretty_;
};

std::string json_escape(std::string_view s);

}  // namespace tessera::cli

// Each subcommand file defines one of these; main.cpp registers them all.
namespace tessera::cli {
void add_info_command(CLI::App& app, int& exit_code);
void add_encode_command(CLI::App& app, int& exit_code);
void add_decode_command(CLI::App& app, int& exit_code);
void add_convert_command(CLI::App& app, int& exit_code);
void add_strip_command(CLI::App& app, int& exit_code);
void add_measure_command(CLI::App& app, int& exit_code);
void add_render_command(CLI::App& app, int& exit_code);
void add_simplify_command(CLI::App& app, int& exit_code);
void add_lods_command(CLI::App& app, int& exit_code);
void add_compare_command(CLI::App& app, int& exit_code);
}  // namespace tessera::cli
