#pragma once
// A plain HTTP/1.0 GET to a server on this machine (the web node), for tests
// that need no browser: the status code, the headers and the body.
#include <string>

#include "common/loopback.h"

namespace multiscope::testing {

struct HttpReply {
  int status = 0;       // 0: no connection or no HTTP answer
  std::string headers;  // as sent, one "Name: value" a line
  std::string body;

  // The value of header `name` (case as sent), empty when absent.
  std::string header(const std::string& name) const {
    const std::string key = "\r\n" + name + ": ";
    const auto at = headers.find(key);
    if (at == std::string::npos) return "";
    const auto from = at + key.size();
    return headers.substr(from, headers.find("\r\n", from) - from);
  }
};

// `url` is http://127.0.0.1:PORT/...; only loopback IPv4 addresses.
inline HttpReply http_get(const std::string& url) {
  HttpReply r;
  const std::string prefix = "http://127.0.0.1:";
  if (url.rfind(prefix, 0) != 0) return r;
  const auto slash = url.find('/', prefix.size());
  const int port = std::stoi(url.substr(prefix.size(), slash - prefix.size()));
  const std::string path = slash == std::string::npos ? "/" : url.substr(slash);
  const int fd = connect_loopback(port);
  if (fd < 0) return r;
  const std::string req = "GET " + path + " HTTP/1.0\r\nHost: 127.0.0.1\r\n\r\n";
  if (::send(fd, req.data(), req.size(), 0) != ssize_t(req.size())) {
    ::close(fd);
    return r;
  }
  std::string all;
  char buf[4096];
  for (ssize_t n; (n = ::recv(fd, buf, sizeof buf, 0)) > 0;) all.append(buf, size_t(n));
  ::close(fd);
  const auto sp = all.find(' '), end = all.find("\r\n\r\n");
  if (all.rfind("HTTP/", 0) != 0 || sp == std::string::npos || end == std::string::npos) return r;
  r.status = std::atoi(all.c_str() + sp + 1);
  r.headers = all.substr(0, end + 2);
  r.body = all.substr(end + 4);
  return r;
}

}  // namespace multiscope::testing
