#pragma once
// Runs the built `multiscope` command as a process (its path is the
// MULTISCOPE_BIN compile definition) and captures its exit code and output.
#include <sys/wait.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace multiscope::testing {

struct CliResult {
  int code = -1;
  std::string out, err;
};

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::ostringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

inline std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) {
    if (c == '\'')
      q.append("'\\''");
    else
      q.push_back(c);
  }
  q.push_back('\'');
  return q;
}

inline int count_lines(const std::string& s) { return int(std::count(s.begin(), s.end(), '\n')); }

// stdout and stderr go through files in `scratch` (a directory the caller owns).
inline CliResult run_cli(const std::vector<std::string>& args, const std::filesystem::path& scratch) {
  std::string cmd = shell_quote(MULTISCOPE_BIN);
  for (const auto& a : args) cmd.append(" ").append(shell_quote(a));
  const std::filesystem::path out = scratch / "stdout.txt", err = scratch / "stderr.txt";
  cmd.append(" >")
      .append(shell_quote(out.string()))
      .append(" 2>")
      .append(shell_quote(err.string()))
      .append(" </dev/null");
  const int status = std::system(cmd.c_str());
  CliResult r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

}  // namespace multiscope::testing
