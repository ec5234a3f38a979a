// Helpers for tests that run the built `tessera` binary: capture exit code, stdout and stderr.
#pragma once

#include <sys/wait.h>

#include <cstdio>
#include <fstream>
#include <regex>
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

// Value text of "key": <value> in a flat-enough JSON document (first occurrence), or "" when absent.
inline std::string json_field(const std::string& json, const std::string& key) {
  const std::regex re("\"" + key + "\"\\s*:\\s*(\"[^\"]*\"|[-+0-9.eE]+|true|false|null)");
  std::smatch m;
  return std::regex_search(json, m, re) ? m[1].str() : std::string();
}

}  // namespace tessera::testing
