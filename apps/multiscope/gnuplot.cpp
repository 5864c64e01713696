#include "gnuplot.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "multiscope/common/error.h"

extern char** environ;

namespace multiscope::cli {

std::string gnuplot_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("''") : std::string(1, c);
  return q + "'";
}

std::string gnuplot_png_terminal(int w, int h) {
  const std::string size = " size " + std::to_string(w) + "," + std::to_string(h);
  return "if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) { set terminal pngcairo" + size +
         " font 'sans,10' } else { set terminal png" + size + " }\n";
}

void run_gnuplot(const std::string& script, const std::string& what) {
  int in[2], err[2];
  if (::pipe(in) != 0 || ::pipe(err) != 0) throw RuntimeFailure(what + ": cannot start gnuplot (pipe failed)");
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_adddup2(&fa, in[0], 0);
  posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_adddup2(&fa, err[1], 2);
  for (int fd : {in[0], in[1], err[0], err[1]}) posix_spawn_file_actions_addclose(&fa, fd);
  char arg0[] = "gnuplot";
  char* argv[] = {arg0, nullptr};
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, "gnuplot", &fa, nullptr, argv, environ);
  posix_spawn_file_actions_destroy(&fa);
  ::close(in[0]);
  ::close(err[1]);
  if (rc != 0) {
    ::close(in[1]);
    ::close(err[0]);
    throw RuntimeFailure(what + ": cannot run gnuplot (" + std::strerror(rc) + "; Debian package gnuplot-nox)");
  }
  // The script is small (a few kB): it fits the pipe, so writing it all
  // before reading gnuplot's messages cannot deadlock.
  size_t done = 0;
  while (done < script.size()) {
    const ssize_t n = ::write(in[1], script.data() + done, script.size() - done);
    if (n <= 0) break;
    done += size_t(n);
  }
  ::close(in[1]);
  std::string messages;
  char buf[512];
  for (ssize_t n; (n = ::read(err[0], buf, sizeof buf)) > 0;) messages.append(buf, size_t(n));
  ::close(err[0]);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0 || done < script.size()) {
    std::string line;
    for (size_t p = 0; p < messages.size() && line.empty();) {  // the first non-blank line
      const size_t e = messages.find('\n', p);
      line = messages.substr(p, e == std::string::npos ? std::string::npos : e - p);
      if (line.find_first_not_of(" \t^") == std::string::npos) line.clear();
      p = e == std::string::npos ? messages.size() : e + 1;
    }
    throw RuntimeFailure(what + ": gnuplot failed" + (line.empty() ? std::string() : " (" + line + ")"));
  }
}

}  // namespace multiscope::cli
