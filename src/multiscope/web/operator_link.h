#pragma once
// The web node's link to the operator node: the page's gamepad samples
// relayed as MasterInput requests (the operator node applies its dead-man
// rule and input timeout to them, and commands the devices), and its status.
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <zmq.hpp>

#include "multiscope/net/request_client.h"
#include "multiscope/web/api_requests.h"

namespace multiscope::web {

struct OperatorLinkOptions {
  net::RequestClientOptions commands;  // endpoint, CURVE keys, client name
};

class OperatorLink {
 public:
  explicit OperatorLink(OperatorLinkOptions options);
  // The operator node's status after taking the sample. InputError with the
  // node's reason when it refused it, RuntimeFailure when it did not answer.
  nlohmann::json relay(const MasterRequest& sample);
  nlohmann::json status();

 private:
  nlohmann::json ask(net::pb::Envelope e);

  zmq::context_t context_{1};
  std::mutex mu_;  // the request client serves the HTTP threads one at a time
  std::unique_ptr<net::RequestClient> client_;
};

// The operator node's status as the page reads it.
nlohmann::json operator_status_json(const net::pb::OperatorStatus& s);

}  // namespace multiscope::web
