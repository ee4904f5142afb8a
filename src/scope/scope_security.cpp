#include "scope/scope_security.h"

#include <fcntl.h>
#include <sys/random.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "config/output_file.h"
#include "scope/errors.h"

namespace armctl::scope {

namespace {

std::string lowercase(std::string_view text) {
  std::string out(text);
  std::transform(out.begin(), out.end(), out.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

// The host as it appears in a Host header: an IPv6 address in brackets.
std::string host_for_header(const std::string& host) {
  return host.find(':') != std::string::npos ? "[" + host + "]" : host;
}

}  // namespace

std::string new_token() {
  unsigned char bytes[32];
  std::size_t got = 0;
  while (got < sizeof bytes) {
    const ssize_t n = getrandom(bytes + got, sizeof bytes - got, 0);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) throw ScopeError(std::string("getrandom: ") + std::strerror(errno));
    got += static_cast<std::size_t>(n);
  }
  static constexpr char kHex[] = "0123456789abcdef";
  std::string token;
  for (const unsigned char b : bytes) {
    token += kHex[b >> 4];
    token += kHex[b & 0xf];
  }
  return token;
}

bool token_matches(std::string_view given, std::string_view expected) noexcept {
  if (given.size() != expected.size() || expected.empty()) return false;
  unsigned char difference = 0;
  for (std::size_t i = 0; i < expected.size(); ++i) {
    difference |= static_cast<unsigned char>(given[i] ^ expected[i]);
  }
  return difference == 0;
}

std::string request_token(std::string_view x_armctl_token, std::string_view authorization) {
  if (!x_armctl_token.empty()) return std::string(x_armctl_token);
  constexpr std::string_view kBearer = "Bearer ";
  if (authorization.size() > kBearer.size() &&
      lowercase(authorization.substr(0, kBearer.size())) == "bearer ") {
    return std::string(authorization.substr(kBearer.size()));
  }
  return "";
}

void write_token_file(const std::string& path, const std::string& token) {
  // A new file renamed into place (config/output_file.h); 0640 whatever the umask, set before
  // the token is in it.
  OutputFile f(path, Existing::kReplace, 0600);
  if (f.ok() && fchmod(fileno(f.stream()), 0640) != 0) {
    throw ScopeError(path + ": cannot write the token: " + std::strerror(errno));
  }
  if (f.ok()) std::fputs((token + "\n").c_str(), f.stream());
  if (!f.commit()) throw ScopeError(path + ": cannot write the token: " + f.why());
}

std::optional<ListenAddress> parse_listen(const std::string& text, std::string& error) {
  ListenAddress a;
  std::string port_text;
  if (!text.empty() && text.front() == '[') {
    const auto close = text.find("]:");
    if (close == std::string::npos) {
      error = "expected [IPV6]:PORT, got '" + text + "'";
      return std::nullopt;
    }
    a.host = text.substr(1, close - 1);
    port_text = text.substr(close + 2);
  } else {
    const auto colon = text.rfind(':');
    if (colon == std::string::npos || colon == 0 || text.find(':') != colon) {
      error = "expected HOST:PORT (e.g. 127.0.0.1:8080), got '" + text + "'";
      return std::nullopt;
    }
    a.host = text.substr(0, colon);
    port_text = text.substr(colon + 1);
  }
  const bool digits = !port_text.empty() && port_text.size() <= 5 &&
                      std::all_of(port_text.begin(), port_text.end(),
                                  [](unsigned char c) { return std::isdigit(c) != 0; });
  if (!digits || std::stoi(port_text) > 65535) {
    error = "expected a port 0..65535 after the host, got '" + text + "'";
    return std::nullopt;
  }
  a.port = std::stoi(port_text);
  a.host = lowercase(a.host);
  if (a.host == "0.0.0.0" || a.host == "::" || a.host.empty()) {
    error = "'" + text +
            "': a wildcard address; give the one address the page is opened at (the Host check "
            "needs it)";
    return std::nullopt;
  }
  return a;
}

bool is_loopback(const std::string& host) {
  return host == "localhost" || host == "::1" || host.rfind("127.", 0) == 0;
}

std::vector<std::string> allowed_hosts(const ListenAddress& address) {
  const std::string port = ":" + std::to_string(address.port);
  std::vector<std::string> out{lowercase(host_for_header(address.host)) + port};
  if (address.host == "127.0.0.1" || address.host == "::1") out.push_back("localhost" + port);
  if (address.host == "localhost") {
    out.push_back("127.0.0.1" + port);
    out.push_back("[::1]" + port);
  }
  return out;
}

bool host_allowed(std::string_view host_header, const std::vector<std::string>& allowed) {
  const std::string host = lowercase(host_header);
  return std::find(allowed.begin(), allowed.end(), host) != allowed.end();
}

bool origin_allowed(std::optional<std::string_view> origin_header,
                    const std::vector<std::string>& allowed) {
  if (!origin_header) return true;
  const std::string origin = lowercase(*origin_header);
  constexpr std::string_view kScheme = "http://";
  if (origin.rfind(kScheme, 0) != 0) return false;
  return host_allowed(std::string_view(origin).substr(kScheme.size()), allowed);
}

std::optional<std::string> request_refusal(const RequestFacts& request,
                                           const std::vector<std::string>& allowed,
                                           std::string_view token) {
  if (!request.repeated.empty()) return "more than one " + request.repeated.front() + " header";
  if (!host_allowed(request.host, allowed)) {
    return "Host '" + request.host + "' is not this scope's address (" + allowed.front() + ")";
  }
  if (request.method == "GET" || request.method == "HEAD") return std::nullopt;
  if (!origin_allowed(request.origin, allowed)) {
    return "Origin '" + request.origin.value_or("") + "' is not this scope's page";
  }
  if (!token_matches(request.token, token)) {
    return request.token.empty() ? "control needs the token (open the URL armctl scope printed)"
                                 : "wrong token";
  }
  return std::nullopt;
}

}  // namespace armctl::scope
