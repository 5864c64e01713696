#pragma once
// events.jsonl: one JSON object per line, appended through a buffer. A write
// the file system refuses cuts the file back to its last whole line, so a
// reader never meets half an event.
#include <cstdint>
#include <string>

namespace multiscope::record {

class EventLog {
 public:
  explicit EventLog(std::string path);  // RuntimeFailure when it cannot be created
  ~EventLog();
  EventLog(const EventLog&) = delete;
  EventLog& operator=(const EventLog&) = delete;

  // One line (without its newline); written at the next flush or when the buffer fills.
  void append(const std::string& line);
  // RuntimeFailure when the file system refuses (the file then ends at its
  // last whole line and is closed).
  void flush();
  void close();
  uint64_t lines() const { return lines_; }
  uint64_t bytes() const { return written_; }

 private:
  [[noreturn]] void fail(int err);
  std::string path_;
  int fd_ = -1;
  std::string buffer_;
  uint64_t written_ = 0, lines_ = 0;
};

}  // namespace multiscope::record
