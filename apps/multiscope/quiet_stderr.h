#pragma once
// Codec libraries (libpng, libjpeg) print their own complaints to stderr on a
// corrupt file before OpenCV returns an empty image; the CLI promises one
// line per error, so it silences fd 2 while decoding and reports the error
// itself. Single-threaded use in the CLI only.
#include <fcntl.h>
#include <unistd.h>

namespace multiscope::cli {

class QuietStderr {
 public:
  QuietStderr() {
    saved_ = ::dup(2);
    const int devnull = ::open("/dev/null", O_WRONLY);
    if (saved_ >= 0 && devnull >= 0) ::dup2(devnull, 2);
    if (devnull >= 0) ::close(devnull);
  }
  ~QuietStderr() {
    if (saved_ >= 0) {
      ::dup2(saved_, 2);
      ::close(saved_);
    }
  }
  QuietStderr(const QuietStderr&) = delete;
  QuietStderr& operator=(const QuietStderr&) = delete;

 private:
  int saved_ = -1;
};

// read_grey8 with the codecs' own messages silenced.
template <class F>
auto quietly(F&& f) {
  QuietStderr q;
  return f();
}

}  // namespace multiscope::cli
