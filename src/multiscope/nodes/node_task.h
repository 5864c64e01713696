#pragma once
// A task the vision node runs on a thread of its own (the selective field of
// view, autofocus, an assembly): started by a request, followed by the
// node's loop, cancelled by a client, the operator or the node's shutdown.
#include <string>

#include "multiscope/net/protocol.h"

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

}  // namespace multiscope::nodes
