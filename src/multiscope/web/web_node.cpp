#include "multiscope/web/web_node.h"

#include <httplib.h>
#include <sys/socket.h>
#include <sys/time.h>

#include <chrono>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <thread>

#include "multiscope/common/error.h"
#include "multiscope/db/parts_db.h"
#include "multiscope/web/api_requests.h"
#include "multiscope/web/page_config.h"

namespace multiscope::web {

using nlohmann::json;

namespace {
void reply_json(httplib::Response& res, const json& body, int status = 200) {
  res.status = status;
  res.set_header("Cache-Control", "no-store");
  res.set_content(body.dump(), "application/json");
}

void reply_error(httplib::Response& res, int status, const std::string& why) {
  reply_json(res, {{"error", why}}, status);
}

std::uint64_t query_number(const httplib::Request& req, const char* name, std::uint64_t fallback) {
  return web::query_number(req.params, name, fallback);
}

// The view index of a /api/views/N/... path.
int view_of(const httplib::Request& req) { return view_index(req.matches[1]); }

json parts_json(const std::string& path) {
  json out = json::array();
  if (path.empty() || !std::filesystem::exists(path)) return out;
  const db::PartsDb parts = db::PartsDb::open(path, db::PartsDb::Access::read_only);
  for (const db::PartSummary& p : parts.list())
    out.push_back({{"name", p.name},
                   {"description", p.description},
                   {"size_um", {p.size_um.width, p.size_um.height}},
                   {"created_utc", p.created_utc},
                   {"zooms", p.zooms}});
  return out;
}

// A view's histogram as the page reads it: its frame's number, the 256 bins and their statistics.
json histogram_json(VisionLink& vision, int view) {
  const auto [seq, h] = vision.histogram(view);
  return {{"view", view},         {"seq", seq},       {"bins", h.bins},
          {"mean", h.stats.mean}, {"p1", h.stats.p1}, {"p99", h.stats.p99}};
}

// How near a click a part is looked for: within its own length (500 um when it is not in the database).
double part_radius_um(const std::string& parts_db, const std::string& part) {
  for (const json& p : parts_json(parts_db))
    if (p["name"] == part) return std::max(p["size_um"][0].get<double>(), p["size_um"][1].get<double>());
  return 500;
}
}  // namespace

WebNode::WebNode(WebNodeOptions options) : options_(std::move(options)) {
  check_access_settings(options_.bind, options_.token);
  if (!std::filesystem::exists(std::filesystem::path(options_.assets_dir) / "index.html"))
    throw InputError("--assets " + options_.assets_dir + ": no index.html (build the page: cmake --build builds it)");
  if (options_.stage) stage_ = std::make_unique<StageLink>(*options_.stage);
  if (options_.vision) vision_ = std::make_unique<VisionLink>(*options_.vision);
  if (options_.operator_node) operator_link_ = std::make_unique<OperatorLink>(*options_.operator_node);
  server_ = std::make_unique<httplib::Server>();
  const int threads = options_.http_threads;
  server_->new_task_queue = [threads] { return new httplib::ThreadPool(std::size_t(threads)); };
  server_->set_payload_max_length(64 * 1024);
  // cpp-httplib's write timeout only bounds the wait for a socket to become
  // writable; its send() then blocks until the whole response is taken, for
  // ever when the client never reads. A send timeout on the listening
  // socket (accepted ones inherit it on Linux) bounds the send itself.
  server_->set_write_timeout(options_.write_timeout);
  server_->set_keep_alive_timeout(options_.idle_timeout_s);
  server_->set_read_timeout(options_.idle_timeout_s, 0);
  const std::chrono::milliseconds send_timeout = options_.write_timeout;
  server_->set_socket_options([send_timeout](int sock) {
    httplib::default_socket_options(sock);
    const auto us = std::chrono::duration_cast<std::chrono::microseconds>(send_timeout).count();
    const timeval tv{time_t(us / 1000000), suseconds_t(us % 1000000)};
    setsockopt(sock, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof tv);
  });
  add_routes();
  if (!server_->set_mount_point("/", options_.assets_dir))
    throw InputError("--assets " + options_.assets_dir + ": not a folder");
  port_ = options_.bind.port == 0
              ? server_->bind_to_any_port(options_.bind.host)
              : (server_->bind_to_port(options_.bind.host, options_.bind.port) ? options_.bind.port : -1);
  if (port_ <= 0)
    throw RuntimeFailure("--bind " + options_.bind.host + ":" + std::to_string(options_.bind.port) +
                         ": cannot bind (in use?)");
}

WebNode::~WebNode() {
  if (server_) server_->stop();
}

std::string WebNode::url() const {
  const bool v6 = options_.bind.host.find(':') != std::string::npos;
  return "http://" + (v6 ? "[" + options_.bind.host + "]" : options_.bind.host) + ":" + std::to_string(port_) + "/";
}

void WebNode::log(const std::string& line) const {
  if (options_.log) options_.log(line);
}

void WebNode::run(const std::atomic<bool>& stop) {
  std::thread serving([this] { server_->listen_after_bind(); });
  while (!stop) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  server_->stop();
  serving.join();
}

void WebNode::add_routes() {
  httplib::Server& s = *server_;
  const std::string token = options_.token;
  // Every request, the page's files included, passes the token check.
  s.set_pre_routing_handler([this, token](const httplib::Request& req, httplib::Response& res) {
    if (token.empty()) return httplib::Server::HandlerResponse::Unhandled;
    std::string given;
    const std::string auth = req.get_header_value("Authorization");
    if (auth.rfind("Bearer ", 0) == 0) given = auth.substr(7);
    if (given.empty()) given = token_from_cookie(req.get_header_value("Cookie"));
    if (given.empty() && req.has_param("token")) {
      given = req.get_param_value("token");
      if (tokens_equal(given, token))  // the page opened with ?token=: later requests carry the cookie
        res.set_header("Set-Cookie", std::string(kTokenCookie) + "=" + token + "; Path=/; HttpOnly; SameSite=Strict");
    }
    if (tokens_equal(given, token)) return httplib::Server::HandlerResponse::Unhandled;
    log("refused " + req.method + " " + req.path + " from " + req.remote_addr + ": no valid token");
    reply_error(res, 401, "a valid token is required (open the page as /?token=...)");
    return httplib::Server::HandlerResponse::Handled;
  });
  s.set_exception_handler([this](const httplib::Request& req, httplib::Response& res, std::exception_ptr ep) {
    try {
      std::rethrow_exception(ep);
    } catch (const InputError& e) {
      reply_error(res, 400, e.what());
    } catch (const RuntimeFailure& e) {  // a node or the network failed: not the page's fault
      log(req.method + " " + req.path + ": " + e.what());
      reply_error(res, 503, e.what());
    } catch (const std::exception& e) {
      log(req.method + " " + req.path + ": internal error: " + e.what());
      reply_error(res, 500, std::string("internal error: ") + e.what());
    }
  });

  const json config = page_config(options_.rig);
  s.Get("/api/config", [this, config](const httplib::Request&, httplib::Response& res) {
    json c = config;
    c["stage"] = bool(stage_);
    c["vision"] = bool(vision_);
    c["operator"] = bool(operator_link_);
    reply_json(res, c);
  });

  s.Get("/api/stage", [this](const httplib::Request&, httplib::Response& res) {
    if (!stage_) return reply_error(res, 503, "no stage node");
    const StageReadout r = stage_->readout();
    if (!r.known) return reply_error(res, 503, "no position from the stage node yet");
    json j{{"x_um", r.x_um}, {"y_um", r.y_um}, {"z_um", r.z_um}, {"moving", r.moving}, {"age_s", r.age_s}};
    if (!r.last_move_state.empty()) j["last_move"] = {{"state", r.last_move_state}, {"reason", r.last_move_reason}};
    if (r.arm_known)
      j["arm"] = {{"x_um", r.arm_x_um},
                  {"y_um", r.arm_y_um},
                  {"z_um", r.arm_z_um},
                  {"jaw_width_um", r.jaw_width_um},
                  {"moving", r.arm_moving}};
    reply_json(res, j);
  });
  s.Post("/api/stage/jog", [this](const httplib::Request& req, httplib::Response& res) {
    if (!stage_) return reply_error(res, 503, "no stage node");
    const JogRequest j = parse_jog(req.body);
    stage_->jog(j.dx_um, j.dy_um);
    reply_json(res, {{"ok", true}});
  });
  s.Post("/api/stage/move_to", [this](const httplib::Request& req, httplib::Response& res) {
    if (!stage_) return reply_error(res, 503, "no stage node");
    const MoveToRequest m = parse_move_to(req.body);
    stage_->move_to(m.x_um, m.y_um);
    reply_json(res, {{"ok", true}});
  });
  // Stop halts everything: the stage and the manipulator first, then the running task.
  s.Post("/api/stage/stop", [this](const httplib::Request& req, httplib::Response& res) {
    if (!stage_) return reply_error(res, 503, "no stage node");
    const std::string why = parse_stop_reason(req.body);
    stage_->stop(why);
    const bool cancelled = vision_ && vision_->cancel_task(why);
    log("stop from " + req.remote_addr + (cancelled ? " (the task cancelled)" : ""));
    reply_json(res, {{"ok", true}, {"task_cancelled", cancelled}});
  });

  add_view_routes();
  add_operator_routes();

  const std::string parts_db = options_.parts_db;
  s.Get("/api/parts",
        [parts_db](const httplib::Request&, httplib::Response& res) { reply_json(res, parts_json(parts_db)); });
}

// The page's gamepad: each sample relayed to the operator node, which owns
// the dead-man rule; the reply is the operator node's status.
void WebNode::add_operator_routes() {
  httplib::Server& s = *server_;
  s.Post("/api/master", [this](const httplib::Request& req, httplib::Response& res) {
    if (!operator_link_) return reply_error(res, 503, "no operator node (start the web node with --operator)");
    reply_json(res, operator_link_->relay(parse_master(req.body)));
  });
  s.Get("/api/operator", [this](const httplib::Request&, httplib::Response& res) {
    if (!operator_link_) return reply_error(res, 503, "no operator node (start the web node with --operator)");
    reply_json(res, operator_link_->status());
  });
}

}  // namespace multiscope::web

namespace multiscope::web {

void WebNode::add_view_routes() {
  httplib::Server& s = *server_;
  // Long poll: the next frame newer than ?after=, or 204 after a second without one.
  s.Get(R"(/api/views/(\d+)/frame)", [this](const httplib::Request& req, httplib::Response& res) {
    if (!vision_) return reply_error(res, 503, "no vision node");
    const int view = view_of(req);
    const std::uint64_t after = query_number(req, "after", 0);
    const std::optional<ViewFrame> f = vision_->next_frame(view, after, std::chrono::milliseconds(1000));
    if (!f) {
      res.status = 204;
      return;
    }
    // A camera that is down: the reason, naming it, never an old picture.
    if (f->jpeg.empty())
      return reply_error(res, 503, f->meta.value("error", "view " + std::to_string(view) + ": no frame"));
    res.set_header("Cache-Control", "no-store");
    res.set_header("X-Multiscope-Frame", f->meta.dump());
    res.set_content(f->jpeg, "image/jpeg");
  });
  // Every view's newest frame in one reply, once one is newer than ?after= (a
  // page's one request per frame set): the JPEGs back to back; in
  // X-Multiscope-Frames each view's overlay data and byte count, in order,
  // and how long the request was held waiting (the page's pacing, docs/web.md).
  s.Get("/api/frames", [this](const httplib::Request& req, httplib::Response& res) {
    if (!vision_) return reply_error(res, 503, "no vision node");
    const FramesQuery q = parse_frames_query(req.params);
    std::optional<std::chrono::milliseconds> max_age;
    if (q.max_age_ms) max_age = std::chrono::milliseconds(*q.max_age_ms);
    const auto asked = std::chrono::steady_clock::now();
    const std::optional<std::vector<ViewFrame>> frames =
        vision_->next_frames(q.after, max_age, std::chrono::seconds(1));
    if (!frames) {
      res.status = 204;
      return;
    }
    const double held_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - asked).count();
    nlohmann::json views = nlohmann::json::array();
    std::string body;
    for (const ViewFrame& f : *frames) {
      nlohmann::json meta = f.meta.is_object() ? f.meta : nlohmann::json::object();
      meta["bytes"] = f.jpeg.size();
      views.push_back(std::move(meta));
      body += f.jpeg;
    }
    res.set_header("Cache-Control", "no-store");
    res.set_header("X-Multiscope-Frames", nlohmann::json{{"held_ms", held_ms}, {"views", views}}.dump());
    res.set_content(std::move(body), "application/octet-stream");
  });
  s.Get(R"(/api/views/(\d+)/histogram)", [this](const httplib::Request& req, httplib::Response& res) {
    if (!vision_) return reply_error(res, 503, "no vision node");
    reply_json(res, histogram_json(*vision_, view_of(req)));
  });
  // Every view's histogram in one reply (a page's one request for all of them).
  s.Get("/api/histograms", [this](const httplib::Request&, httplib::Response& res) {
    if (!vision_) return reply_error(res, 503, "no vision node");
    nlohmann::json views = nlohmann::json::array();
    for (std::size_t v = 0; v < vision_->views(); ++v) views.push_back(histogram_json(*vision_, int(v)));
    reply_json(res, {{"views", views}});
  });
  s.Post(R"(/api/views/(\d+)/levels)", [this](const httplib::Request& req, httplib::Response& res) {
    if (!vision_) return reply_error(res, 503, "no vision node");
    const LevelsRequest l = parse_levels(req.body);
    const int view = view_of(req);
    const std::string pipeline = vision_->set_levels(view, l.black, l.white);
    log("camera " + std::to_string(view) + " pipeline: " + pipeline);
    reply_json(res, {{"ok", true}, {"pipeline", pipeline}});
  });
  // Click-to-centre: a part and a pixel of one view.
  s.Post("/api/center", [this](const httplib::Request& req, httplib::Response& res) {
    if (!vision_) return reply_error(res, 503, "no vision node");
    const CenterRequest c = parse_center(req.body, options_.rig.cameras.size());
    const std::string& part = c.part;
    const geometry::ViewGeometry& g = options_.rig.cameras[std::size_t(c.view)].geometry;
    const cv::Point2d um = g.to_um({c.x_px, c.y_px});
    const double radius_um = part_radius_um(options_.parts_db, part);
    const std::string task_id = vision_->center_part(part, um.x, um.y, radius_um);
    log("centre " + part + " near (" + std::to_string(um.x) + ", " + std::to_string(um.y) + ") um: task " + task_id);
    json t = vision_->task();
    if (t.empty() || t.value("task_id", "") != task_id)
      t = {{"task_id", task_id}, {"state", "running"}, {"part", part}};
    reply_json(res, t);
  });
  // Autofocus on a part: its top into the high zoom's focus on the stage's z.
  s.Post("/api/focus", [this](const httplib::Request& req, httplib::Response& res) {
    if (!vision_) return reply_error(res, 503, "no vision node");
    const std::string part = parse_focus_part(req.body);
    const std::string task_id = vision_->focus_part(part);
    log("focus " + part + ": task " + task_id);
    json t = vision_->task();
    if (t.empty() || t.value("task_id", "") != task_id)
      t = {{"task_id", task_id}, {"kind", "focus"}, {"state", "running"}, {"part", part}};
    reply_json(res, t);
  });
  // Pick and place: the part clicked in a view, to a site or to a point clicked in a view (world, at the
  // stage's position now: the goal is kept in plate coordinates).
  s.Post("/api/assemble", [this](const httplib::Request& req, httplib::Response& res) {
    if (!vision_) return reply_error(res, 503, "no vision node");
    const AssembleRequest a = parse_assemble(req.body, options_.rig.cameras.size());
    const cv::Point2d part_um =
        options_.rig.cameras[std::size_t(a.part.view)].geometry.to_um({a.part.x_px, a.part.y_px});
    cv::Point2d goal_um = options_.rig.cameras[std::size_t(a.goal_view)].geometry.to_um({a.goal_x_px, a.goal_y_px});
    if (a.site.empty()) {
      if (!stage_) return reply_error(res, 503, "no stage node: a clicked goal needs the stage's position");
      const StageReadout r = stage_->readout();
      if (!r.known) return reply_error(res, 503, "no position from the stage node yet");
      goal_um -= cv::Point2d(r.x_um, r.y_um);
    }
    const std::string task_id =
        vision_->assemble_part(a.part.part, part_um.x, part_um.y, part_radius_um(options_.parts_db, a.part.part),
                               goal_um.x, goal_um.y, a.angle_deg, a.site);
    std::string to = a.site;
    if (to.empty()) to = cv::format("(%.1f, %.1f) um", goal_um.x, goal_um.y);
    log("assemble " + a.part.part + " to " + to + ": task " + task_id);
    json t = vision_->task();
    if (t.empty() || t.value("task_id", "") != task_id)
      t = {{"task_id", task_id}, {"kind", "assemble"}, {"state", "running"}, {"part", a.part.part}};
    reply_json(res, t);
  });
  s.Get("/api/task", [this](const httplib::Request&, httplib::Response& res) {
    if (!vision_) return reply_error(res, 503, "no vision node");
    reply_json(res, vision_->task());
  });
}

}  // namespace multiscope::web
