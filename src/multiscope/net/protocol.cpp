#include "multiscope/net/protocol.h"

#include <cstdio>
#include <random>
#include <stdexcept>

#include "multiscope/common/error.h"

namespace multiscope::net {

pb::Reply ok_reply(const std::string& command_id) {
  pb::Reply r;
  r.set_version(kProtocolVersion);
  r.set_command_id(command_id);
  r.set_ok(true);
  return r;
}

pb::Reply error_reply(const std::string& command_id, pb::ErrorCode code, const std::string& reason) {
  pb::Reply r;
  r.set_version(kProtocolVersion);
  r.set_command_id(command_id);
  r.set_ok(false);
  r.set_code(code);
  r.set_reason(reason);
  return r;
}

ParsedRequest parse_request(const void* data, std::size_t size) {
  ParsedRequest p;
  if (size > kMaxMessageBytes) {
    p.error = error_reply("", pb::OVERSIZED,
                          "message of " + std::to_string(size) + " bytes is above the limit of " +
                              std::to_string(kMaxMessageBytes) + " bytes");
    return p;
  }
  pb::Envelope e;
  if (size == 0 || !e.ParseFromArray(data, int(size))) {
    p.error = error_reply("", pb::MALFORMED, "not a multiscope.v1.Envelope (" + std::to_string(size) + " bytes)");
    return p;
  }
  if (e.version() != kProtocolVersion) {
    p.error = error_reply(e.command_id(), pb::UNSUPPORTED_VERSION,
                          "protocol version " + std::to_string(e.version()) + " is not supported (this node speaks " +
                              std::to_string(kProtocolVersion) + ")");
    return p;
  }
  if (e.payload_case() == pb::Envelope::PAYLOAD_NOT_SET) {
    // Also what an Envelope from a newer build with a payload unknown here parses to.
    p.error = error_reply(e.command_id(), pb::UNKNOWN_PAYLOAD, "no payload this node knows");
    return p;
  }
  if (e.command_id().empty()) {
    p.error = error_reply("", pb::MISSING_COMMAND_ID, "every command needs a command_id");
    return p;
  }
  p.envelope = std::move(e);
  return p;
}

std::string payload_name(const pb::Envelope& e) {
  if (e.payload_case() == pb::Envelope::PAYLOAD_NOT_SET) return "none";
  // The field's name in messages.proto ("move_to", "center_target", ...).
  const auto* field = pb::Envelope::descriptor()->FindFieldByNumber(int(e.payload_case()));
  return field ? std::string(field->name()) : "unknown";
}

std::string new_command_id() {
  std::random_device rd;
  std::uniform_int_distribution<unsigned> byte(0, 255);
  char out[33];
  for (int i = 0; i < 16; ++i) std::snprintf(out + 2 * i, 3, "%02x", byte(rd));
  return std::string(out, 32);
}

std::string serialize(const google::protobuf::MessageLite& m) {
  std::string s;
  m.SerializeToString(&s);
  return s;
}

void throw_reply_error(const pb::Reply& reply, const std::string& what) {
  const std::string why = what + ": " + pb::ErrorCode_Name(reply.code()) + ": " + reply.reason();
  switch (reply.code()) {
    case pb::BAD_ARGUMENT:
    case pb::REFUSED:
    case pb::UNKNOWN_PART:
    case pb::UNKNOWN_TARGET:
    case pb::UNKNOWN_TASK:
    case pb::UNKNOWN_MOVE:
    case pb::UNKNOWN_PAYLOAD:
    case pb::UNSUPPORTED_VERSION:
      throw InputError(why);
    case pb::FAILED:
    case pb::BUSY:
      throw RuntimeFailure(why);
    default:
      throw std::logic_error(why);
  }
}

}  // namespace multiscope::net
