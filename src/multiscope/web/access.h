#pragma once
// Who may use the web node. On a loopback address it is open to the local
// machine's users unless a token is set; on any other address a token is
// required. A request carries the token as `Authorization: Bearer T`, as the
// cookie the node sets when the page is opened with `?token=T`, or as that
// query parameter itself.
#include <string>

namespace multiscope::web {

struct BindAddress {
  std::string host = "127.0.0.1";
  int port = 8080;  // 0: any free port
};

// "HOST:PORT", "HOST" (port 8080) or ":PORT" (loopback); InputError naming `what`.
BindAddress parse_bind_address(const std::string& text, const std::string& what = "--bind");
bool is_loopback_host(const std::string& host);
// InputError when `host` is not loopback and `token` is empty, or the token is
// too short to be a secret (fewer than 16 characters).
void check_access_settings(const BindAddress& bind, const std::string& token);

// The token's value in a Cookie header ("" when absent).
std::string token_from_cookie(const std::string& cookie_header);
// Compares in time independent of where the strings differ.
bool tokens_equal(const std::string& a, const std::string& b);

constexpr const char* kTokenCookie = "multiscope_token";

}  // namespace multiscope::web
