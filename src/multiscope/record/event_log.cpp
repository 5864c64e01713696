#include "multiscope/record/event_log.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "multiscope/common/error.h"
#include "multiscope/record/ome_tiff_writer.h"

namespace multiscope::record {

namespace {
constexpr size_t kBufferBytes = 64 * 1024;
}

EventLog::EventLog(std::string path) : path_(std::move(path)) {
  fd_ = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) throw RuntimeFailure(path_ + ": cannot create (" + std::strerror(errno) + ")");
}

EventLog::~EventLog() {
  try {
    close();
  } catch (const std::exception&) {
    // Reported by close() when the owner calls it.
  }
}

void EventLog::append(const std::string& line) {
  if (fd_ < 0) throw RuntimeFailure(path_ + ": the event log is closed");
  buffer_ += line;
  buffer_ += '\n';
  ++lines_;
  if (buffer_.size() >= kBufferBytes) flush();
}

void EventLog::flush() {
  size_t done = 0;
  while (done < buffer_.size()) {
    const ssize_t w = ::pwrite(fd_, buffer_.data() + done, buffer_.size() - done, off_t(written_ + done));
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) fail(w < 0 ? errno : ENOSPC);
    done += size_t(w);
  }
  written_ += buffer_.size();
  buffer_.clear();
}

void EventLog::fail(int err) {
  // Back to the last whole line: what was flushed before this buffer.
  const int r = ::ftruncate(fd_, off_t(written_));
  ::close(fd_);
  fd_ = -1;
  buffer_.clear();
  throw RuntimeFailure(path_ + ": cannot write events: " + OmeTiffWriter::describe_errno(err) + " (" +
                       std::strerror(err) + ")" + (r == 0 ? "; the events before are kept" : ""));
}

void EventLog::close() {
  if (fd_ < 0) return;
  flush();
  const int r = ::close(fd_);
  fd_ = -1;
  if (r != 0) throw RuntimeFailure(path_ + ": closing failed (" + std::strerror(errno) + ")");
}

}  // namespace multiscope::record
