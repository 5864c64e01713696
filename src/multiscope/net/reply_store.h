#pragma once
// The recent replies of a node by command id, so that a repeated command is
// answered with the reply it got the first time instead of being executed
// again, also after the node restarted.
//
// The journal file starts with a header line and appends one record per
// reply (4-byte little-endian length, then the serialised Reply). Each put()
// reaches the file (write(2)) before it returns, so a killed process keeps
// every reply it sent; fsync is not called per command (a power cut may lose
// the last ones). When the journal holds twice the capacity it is rewritten
// with the newest `capacity` replies (to a temporary file, then renamed).
#include <cstddef>
#include <deque>
#include <string>
#include <unordered_map>

#include "multiscope/net/protocol.h"

namespace multiscope::net {

class ReplyStore {
 public:
  // An empty path keeps the replies in memory only. A file that is not a
  // journal is an InputError naming it; a torn last record is dropped.
  explicit ReplyStore(std::string path = "", std::size_t capacity = 1024);
  ~ReplyStore();
  ReplyStore(const ReplyStore&) = delete;
  ReplyStore& operator=(const ReplyStore&) = delete;

  const pb::Reply* find(const std::string& command_id) const;
  void put(const pb::Reply& reply);
  std::size_t size() const { return order_.size(); }
  const std::string& path() const { return path_; }

 private:
  void remember(pb::Reply reply);
  void append(const pb::Reply& reply);
  void compact();

  std::string path_;
  std::size_t capacity_;
  int fd_ = -1;
  std::size_t records_in_file_ = 0;
  std::deque<std::string> order_;  // command ids, oldest first
  std::unordered_map<std::string, pb::Reply> replies_;
};

}  // namespace multiscope::net
