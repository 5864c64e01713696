#pragma once
// A task the vision node runs on a thread of its own (the selective field of
// view, autofocus, an assembly): started by a request, followed by the
// node's loop, cancelled by a client, the operator or the node's shutdown.
// NodeTask is what the node sees; ThreadedTask the thread, the clock, the
// cancel and the result that every task shares.
#include <atomic>
#include <chrono>
#include <mutex>
#include <string>
#include <thread>

#include "multiscope/net/protocol.h"
#include "multiscope/nodes/frame_handoff.h"

namespace multiscope::nodes {

class NodeTask {
 public:
  virtual ~NodeTask() = default;
  virtual const std::string& id() const = 0;  // the command id that started it
  virtual std::string kind_name() const = 0;  // "center", "focus", "assemble"
  virtual const std::string& part() const = 0;
  virtual int target_id() const = 0;
  virtual bool done() const = 0;
  // Stops the task with `why` and waits until its thread has stopped the devices it moves.
  virtual void cancel(const std::string& why) = 0;
  // RUNNING, with its progress: what the node reports until it has taken the result.
  virtual net::pb::TaskStatus running_status() const = 0;
  virtual net::pb::TaskStatus result() const = 0;  // once done()
};

class ThreadedTask : public NodeTask {
 public:
  ThreadedTask(const ThreadedTask&) = delete;
  ThreadedTask& operator=(const ThreadedTask&) = delete;
  bool done() const override { return done_; }
  void cancel(const std::string& why) override;
  net::pb::TaskStatus result() const override;

 protected:
  // Takes frames from `frames` from its next set on.
  explicit ThreadedTask(FrameHandoff& frames);
  ~ThreadedTask() override = default;
  // Starts the thread: it runs body() and keeps what it returns as the result. A derived class calls it
  // last in its constructor, and stop() first in its destructor.
  void start();
  void stop(const std::string& why);
  virtual net::pb::TaskStatus body() = 0;
  std::string cancel_reason() const;  // why it was cancelled ("" unless it was)
  double elapsed_s() const;

  FrameHandoff& frames_;
  std::atomic<int> frame_count_{0};

 private:
  using Clock = std::chrono::steady_clock;
  Clock::time_point started_;
  std::atomic<bool> done_{false};
  mutable std::mutex mu_;  // cancel_reason_ and result_
  std::string cancel_reason_;
  net::pb::TaskStatus result_;
  std::thread thread_;
};

}  // namespace multiscope::nodes
