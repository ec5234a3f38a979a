// Helpers for tests that run the built `tessera` binary: capture exit code, stdout and stderr.
#pragma once

#include <sys/wait.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

namespace tessera::testing {

struct RunResult {
  int exit_code = -1;
  std::string out, err;
};

inline std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Runs `TESSERA_BINARY args` through the shell (args must be shell-quoted by the caller).
inline RunResult run_tessera(const std::string& args, const std::string& tmp_prefix) {
  const std::string out = tmp_prefix + ".stdout", err = tmp_prefix + ".stderr";
  const std::string cmd = std::string("'") + TESSERA_BINARY + "' " + args + " >'" + out + "' 2>'" + err + "' </dev/null";
  const int rc = std::system(cmd.c_str());
  RunResult r;
  r.exit_code = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  r.out = slurp(out);
  r.err = slurp(err);
  std::remove(out.c_str());
  std::remove(err.c_str());
  return r;
}

// Value text of "key": <value> in a JSON document (first occurrence; strings keep their quotes), or "" when
// absent. Hand-rolled rather than std::regex: GCC 12 reports false -Wmaybe-uninitialized inside <regex> under
// sanitizer builds.
inline std::string json_field(const std::string& json, const std::string& key) {
  const std::string needle = "\"" + key + "\"";
  for (std::size_t pos = json.find(needle); pos != std::string::npos; pos = json.find(needle, pos + 1)) {
    std::size_t i = pos + needle.size();
    while (i < json.size() && (json[i] == ' ' || json[i] == '\n' || json[i] == '\t')) ++i;
    if (i >= json.size() || json[i] != ':') continue;
    ++i;
    while (i < json.size() && (json[i] == ' ' || json[i] == '\n' || json[i] == '\t')) ++i;
    if (i >= json.size()) return {};
    if (json[i] == '"') {
      const std::size_t end = json.find('"', i + 1);
      return end == std::string::npos ? std::string() : json.substr(i, end - i + 1);
    }
    std::size_t end = i;
    while (end < json.size() && json[end] != ',' && json[end] != '}' && json[end] != ']' && json[end] != '\n' &&
           json[end] != ' ')
      ++end;
    const std::string v = json.substr(i, end - i);
    if (v.empty() || v[0] == '{' || v[0] == '[') return {};
    return v;
  }
  return {};
}

}  // namespace tessera::testing
