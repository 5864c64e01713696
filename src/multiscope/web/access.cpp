#include "multiscope/web/access.h"

#include <cctype>
#include <cstddef>

#include "multiscope/common/error.h"

namespace multiscope::web {

BindAddress parse_bind_address(const std::string& text, const std::string& what) {
  BindAddress b;
  const std::size_t colon = text.rfind(':');
  std::string port_text;
  if (colon == std::string::npos) {
    b.host = text;
  } else {
    b.host = colon == 0 ? "127.0.0.1" : text.substr(0, colon);
    port_text = text.substr(colon + 1);
  }
  if (b.host.size() > 2 && b.host.front() == '[' && b.host.back() == ']') b.host = b.host.substr(1, b.host.size() - 2);
  if (b.host.empty()) throw InputError(what + " '" + text + "': no host");
  if (!port_text.empty()) {
    for (char c : port_text)
      if (!std::isdigit(static_cast<unsigned char>(c)))
        throw InputError(what + " '" + text + "': the port is not a number");
    if (port_text.size() > 5 || std::stoi(port_text) > 65535)
      throw InputError(what + " '" + text + "': the port is above 65535");
    b.port = std::stoi(port_text);
  }
  return b;
}

bool is_loopback_host(const std::string& host) {
  return host == "localhost" || host == "::1" || host.rfind("127.", 0) == 0;
}

void check_access_settings(const BindAddress& bind, const std::string& token) {
  if (!token.empty() && token.size() < 16)
    throw InputError("--token: at least 16 characters (it is the only thing between the network and the stage)");
  if (token.empty() && !is_loopback_host(bind.host))
    throw InputError("--bind " + bind.host + ": not a loopback address, so --token (or --token-file) is required");
}

std::string token_from_cookie(const std::string& cookie_header) {
  const std::string key = std::string(kTokenCookie) + "=";
  std::size_t at = 0;
  while (at < cookie_header.size()) {
    while (at < cookie_header.size() && (cookie_header[at] == ' ' || cookie_header[at] == ';')) ++at;
    const std::size_t end = cookie_header.find(';', at);
    const std::string pair = cookie_header.substr(at, end == std::string::npos ? std::string::npos : end - at);
    if (pair.rfind(key, 0) == 0) return pair.substr(key.size());
    if (end == std::string::npos) break;
    at = end + 1;
  }
  return "";
}

bool tokens_equal(const std::string& a, const std::string& b) {
  unsigned char diff = a.size() == b.size() ? 0 : 1;
  for (std::size_t i = 0; i < a.size(); ++i) diff |= static_cast<unsigned char>(a[i] ^ (i < b.size() ? b[i] : 0));
  return diff == 0;
}

}  // namespace multiscope::web
