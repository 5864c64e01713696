#include "multiscope/nodes/node_task.h"

namespace multiscope::nodes {

ThreadedTask::ThreadedTask(FrameHandoff& frames) : frames_(frames), started_(Clock::now()) { frames_.reset(); }

void ThreadedTask::start() {
  thread_ = std::thread([this] {
    net::pb::TaskStatus s = body();
    std::lock_guard<std::mutex> lock(mu_);
    result_ = std::move(s);
    done_ = true;
  });
}

void ThreadedTask::stop(const std::string& why) {
  if (thread_.joinable()) cancel(why);
}

void ThreadedTask::cancel(const std::string& why) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (cancel_reason_.empty()) cancel_reason_ = why;
  }
  frames_.cancel();
  if (thread_.joinable()) thread_.join();  // the task has stopped its devices when this returns
}

net::pb::TaskStatus ThreadedTask::result() const {
  std::lock_guard<std::mutex> lock(mu_);
  return result_;
}

std::string ThreadedTask::cancel_reason() const {
  std::lock_guard<std::mutex> lock(mu_);
  return cancel_reason_;
}

double ThreadedTask::elapsed_s() const { return std::chrono::duration<double>(Clock::now() - started_).count(); }

}  // namespace multiscope::nodes
