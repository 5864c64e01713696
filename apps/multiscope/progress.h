#pragma once
// Progress of a long run on stderr (stdout stays for results and --json):
// a line rewritten in place on a terminal, a line per quarter otherwise.
#include <unistd.h>

#include <cstdio>
#include <functional>
#include <memory>
#include <string>

namespace multiscope::cli {

inline std::function<void(int, int)> progress_printer(const std::string& what, bool enabled = true) {
  if (!enabled) return {};
  const bool tty = ::isatty(2) != 0;
  auto last_quarter = std::make_shared<int>(-1);
  return [what, tty, last_quarter](int done, int total) {
    if (total <= 0) return;
    if (tty) {
      std::fprintf(stderr, "\r%s: %d/%d", what.c_str(), done, total);
      if (done >= total) std::fprintf(stderr, "\n");
      return;
    }
    const int q = done * 4 / total;
    if (q != *last_quarter) {
      *last_quarter = q;
      std::fprintf(stderr, "%s: %d/%d\n", what.c_str(), done, total);
    }
  };
}

}  // namespace multiscope::cli
