#pragma once
// The wire rules shared by every node and client: protocol version, size
// limits, and turning bytes into an Envelope or into the error reply that
// says why they are not one.
#include <cstddef>
#include <optional>
#include <string>

#include "multiscope/v1/messages.pb.h"

namespace multiscope::net {

namespace pb = ::multiscope::v1;

// The version in every Envelope, Reply and Telemetry (proto/multiscope/v1).
constexpr unsigned kProtocolVersion = 1;
// Requests above this many bytes get an OVERSIZED error reply. Commands are a
// few dozen bytes; 64 KiB leaves room for later ones without inviting abuse.
constexpr std::size_t kMaxMessageBytes = 64 * 1024;
// Beyond this libzmq itself drops the connection (ZMQ_MAXMSGSIZE) before the
// message reaches the node, so a huge message cannot exhaust memory; between
// the two limits the sender gets an error reply.
constexpr std::size_t kZmqMaxMessageBytes = 1024 * 1024;

// An Envelope, or the error reply for bytes that are not a valid one
// (oversized, malformed, another version, no payload, no command id).
struct ParsedRequest {
  std::optional<pb::Envelope> envelope;
  pb::Reply error;  // when !envelope
};
ParsedRequest parse_request(const void* data, std::size_t size);

pb::Reply ok_reply(const std::string& command_id);
pb::Reply error_reply(const std::string& command_id, pb::ErrorCode code, const std::string& reason);

// A failed reply as the exception of its class (docs/errors.md), with
// `what` (who answered) and the node's reason: the request's fault
// (BAD_ARGUMENT, REFUSED, UNKNOWN_*) is an InputError; a failure on the
// node's side (FAILED, BUSY) a RuntimeFailure; anything else an internal
// error (std::logic_error).
[[noreturn]] void throw_reply_error(const pb::Reply& reply, const std::string& what);

// The payload's name, for logs ("move_to", "heartbeat", ...; "none").
std::string payload_name(const pb::Envelope& e);

// A fresh command id: unique across processes and restarts (random 128 bits, hex).
std::string new_command_id();

std::string serialize(const google::protobuf::MessageLite& m);

}  // namespace multiscope::net
