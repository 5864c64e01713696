#pragma once
// The web node: serves the operator page (the built bundle in `assets_dir`)
// and its JSON API over HTTP, and talks to the other nodes only through
// their network interfaces (the stage node through a StageLink). See
// docs/web.md for the routes.
#include <atomic>
#include <chrono>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "multiscope/net/zap_handler.h"
#include "multiscope/rig/rig_config.h"
#include "multiscope/web/access.h"
#include "multiscope/web/operator_link.h"
#include "multiscope/web/stage_link.h"
#include "multiscope/web/vision_link.h"

namespace httplib {
class Server;
}

namespace multiscope::web {

struct WebNodeOptions {
  BindAddress bind;
  std::string token;       // "" = none (loopback only, see check_access_settings)
  std::string assets_dir;  // index.html, app.js, ...
  rig::RigConfig rig;
  std::optional<StageLinkOptions> stage;             // none: the stage routes answer 503
  std::optional<VisionLinkOptions> vision;           // none: no views (the view routes answer 503)
  std::optional<OperatorLinkOptions> operator_node;  // none: no gamepad master (its routes answer 503)
  std::string parts_db;                              // "" or a missing file: no parts
  int http_threads = 16;                             // each open view holds one during its long poll
  // Each connection holds a request thread while the server waits for it
  // (cpp-httplib: a thread per connection). A client that does not take a
  // response in `write_timeout` loses its connection, and one that sends
  // nothing for `idle_timeout_s` too (the library's defaults, 5 s each, let
  // connections that never read starve every other client of frames).
  std::chrono::milliseconds write_timeout{250};
  int idle_timeout_s = 1;  // keep-alive and request read (whole seconds: the library's unit)
  net::LogFn log;
};

class WebNode {
 public:
  explicit WebNode(WebNodeOptions options);  // binds; InputError when it cannot
  ~WebNode();
  WebNode(const WebNode&) = delete;
  WebNode& operator=(const WebNode&) = delete;

  int port() const { return port_; }
  std::string url() const;
  // Serves until `stop` is true.
  void run(const std::atomic<bool>& stop);

 private:
  void add_routes();
  void add_view_routes();
  void add_operator_routes();
  void log(const std::string& line) const;

  WebNodeOptions options_;
  std::unique_ptr<httplib::Server> server_;
  std::unique_ptr<StageLink> stage_;
  std::unique_ptr<VisionLink> vision_;
  std::unique_ptr<OperatorLink> operator_link_;
  int port_ = 0;
};

}  // namespace multiscope::web
