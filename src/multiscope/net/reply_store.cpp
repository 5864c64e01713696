#include "multiscope/net/reply_store.h"

#include <fcntl.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "multiscope/common/error.h"

namespace multiscope::net {

namespace {
const std::string kHeader = "multiscope-replies 1\n";

std::string record(const pb::Reply& r) {
  const std::string body = serialize(r);
  const uint32_t n = uint32_t(body.size());
  std::string out(4, '\0');
  for (int i = 0; i < 4; ++i) out[size_t(i)] = char((n >> (8 * i)) & 0xff);
  return out + body;
}

void write_all(int fd, const std::string& bytes, const std::string& path) {
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t w = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (w < 0) {
      if (errno == EINTR) continue;
      throw RuntimeFailure(path + ": write failed (" + std::strerror(errno) + ")");
    }
    done += size_t(w);
  }
}
}  // namespace

ReplyStore::ReplyStore(std::string path, std::size_t capacity) : path_(std::move(path)), capacity_(capacity) {
  if (capacity_ == 0) throw InputError("reply store: capacity must be positive");
  if (path_.empty()) return;
  std::error_code ec;
  size_t good_bytes = kHeader.size();
  if (std::filesystem::exists(path_, ec)) {
    std::ifstream f(path_, std::ios::binary);
    std::ostringstream ss;
    ss << f.rdbuf();
    const std::string all = ss.str();
    if (all.compare(0, kHeader.size(), kHeader) != 0) throw InputError(path_ + ": not a multiscope reply journal");
    size_t at = kHeader.size();
    while (at + 4 <= all.size()) {
      uint32_t n = 0;
      for (int i = 0; i < 4; ++i) n |= uint32_t(uint8_t(all[at + size_t(i)])) << (8 * i);
      if (at + 4 + n > all.size()) break;  // torn by a crash mid-write
      pb::Reply r;
      if (!r.ParseFromArray(all.data() + at + 4, int(n))) break;
      at += 4 + n;
      good_bytes = at;
      ++records_in_file_;
      remember(std::move(r));
    }
    fd_ = ::open(path_.c_str(), O_WRONLY | O_APPEND);
    if (fd_ < 0) throw RuntimeFailure(path_ + ": cannot open for appending");
    if (::ftruncate(fd_, off_t(good_bytes)) != 0) throw RuntimeFailure(path_ + ": cannot drop a torn record");
  } else {
    std::filesystem::path parent = std::filesystem::path(path_).parent_path();
    if (!parent.empty()) std::filesystem::create_directories(parent, ec);
    fd_ = ::open(path_.c_str(), O_WRONLY | O_APPEND | O_CREAT | O_TRUNC, 0644);
    if (fd_ < 0) throw RuntimeFailure(path_ + ": cannot create the reply journal");
    write_all(fd_, kHeader, path_);
  }
}

ReplyStore::~ReplyStore() {
  if (fd_ >= 0) ::close(fd_);
}

const pb::Reply* ReplyStore::find(const std::string& id) const {
  const auto it = replies_.find(id);
  return it == replies_.end() ? nullptr : &it->second;
}

void ReplyStore::remember(pb::Reply r) {
  const std::string id = r.command_id();
  if (!replies_.count(id)) order_.push_back(id);
  replies_[id] = std::move(r);
  while (order_.size() > capacity_) {
    replies_.erase(order_.front());
    order_.pop_front();
  }
}

void ReplyStore::put(const pb::Reply& reply) {
  if (reply.command_id().empty()) return;
  if (fd_ >= 0) append(reply);
  remember(reply);
  if (fd_ >= 0 && records_in_file_ >= 2 * capacity_) compact();
}

void ReplyStore::append(const pb::Reply& reply) {
  write_all(fd_, record(reply), path_);
  ++records_in_file_;
}

void ReplyStore::compact() {
  const std::string tmp = path_ + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd < 0) throw RuntimeFailure(tmp + ": cannot create");
  std::string bytes = kHeader;
  for (const auto& id : order_) bytes += record(replies_.at(id));
  write_all(fd, bytes, tmp);
  ::fsync(fd);
  ::close(fd);
  if (std::rename(tmp.c_str(), path_.c_str()) != 0) throw RuntimeFailure(path_ + ": cannot replace the journal");
  ::close(fd_);
  fd_ = ::open(path_.c_str(), O_WRONLY | O_APPEND);
  if (fd_ < 0) throw RuntimeFailure(path_ + ": cannot reopen the journal");
  records_in_file_ = order_.size();
}

}  // namespace multiscope::net
