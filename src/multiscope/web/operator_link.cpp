#include "multiscope/web/operator_link.h"

#include "multiscope/common/error.h"

namespace multiscope::web {

namespace pb = net::pb;
using nlohmann::json;

OperatorLink::OperatorLink(OperatorLinkOptions options)
    : client_(std::make_unique<net::RequestClient>(context_, std::move(options.commands))) {}

json OperatorLink::ask(pb::Envelope e) {
  std::lock_guard<std::mutex> lock(mu_);
  const pb::Reply r = net::require_reply(client_->request(std::move(e)), client_->options());
  if (!r.ok()) {
    if (r.code() == pb::BAD_ARGUMENT || r.code() == pb::REFUSED) throw InputError("operator node: " + r.reason());
    throw RuntimeFailure("operator node: " + r.reason());
  }
  return operator_status_json(r.operator_status());
}

json OperatorLink::relay(const MasterRequest& m) {
  pb::Envelope e;
  pb::MasterInput* in = e.mutable_master_input();
  in->set_seq(m.seq);
  in->set_vx(m.vx), in->set_vy(m.vy), in->set_vz(m.vz);
  in->set_dead_man(m.dead_man);
  in->set_take_over(m.take_over);
  in->set_hand_back(m.hand_back);
  in->set_resume(m.resume);
  in->set_device(m.device);
  in->set_scale_um_s(m.scale_um_s);
  in->set_source(m.source);
  return ask(std::move(e));
}

json OperatorLink::status() {
  pb::Envelope e;
  e.mutable_get_operator_status();
  return ask(std::move(e));
}

json operator_status_json(const pb::OperatorStatus& s) {
  return {{"in_control", s.in_control()},
          {"input_fresh", s.input_fresh()},
          {"dead_man", s.dead_man()},
          {"moving", s.moving()},
          {"device", s.device()},
          {"velocity_um_s", {s.vx_um_s(), s.vy_um_s(), s.vz_um_s()}},
          {"master", s.master()},
          {"input_seq", s.input_seq()},
          {"input_source", s.input_source()},
          {"last_stop_reason", s.last_stop_reason()}};
}

}  // namespace multiscope::web
