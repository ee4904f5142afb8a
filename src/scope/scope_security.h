// What keeps other web pages and other users away from `armctl scope`'s controls: the random
// control token, the Host check (a DNS-rebinding page reaches 127.0.0.1 under its own name) and
// the Origin check (a cross-site form or fetch POSTs with the browser's cookies and our address).
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace armctl::scope {

// 32 bytes from getrandom(2) as 64 lowercase hex digits (256 bits: not guessable over HTTP).
// Throws ScopeError if the kernel gives none.
[[nodiscard]] std::string new_token();

// given == expected, in a time that does not depend on where they first differ (a timing
// attack learns nothing but the length, which is public: always 64).
[[nodiscard]] bool token_matches(std::string_view given, std::string_view expected) noexcept;

// The token a request carries: "X-Armctl-Token: T", else "Authorization: Bearer T"; "" none.
[[nodiscard]] std::string request_token(std::string_view x_armctl_token,
                                        std::string_view authorization);

// Writes the token and a newline to path, mode 0640 (the file is made or truncated; a symlink
// there is refused). Throws ScopeError naming the file.
void write_token_file(const std::string& path, const std::string& token);

struct ListenAddress {
  std::string host;  // "127.0.0.1", "localhost", "::1" (without brackets)
  int port = 0;      // 0: any free port, known after bind
};
// "HOST:PORT" or "[V6]:PORT"; nullopt with why in error. A wildcard host (0.0.0.0, ::) is
// refused: the Host check needs the one address the page is reached at.
[[nodiscard]] std::optional<ListenAddress> parse_listen(const std::string& text,
                                                        std::string& error);
[[nodiscard]] bool is_loopback(const std::string& host);

// The Host header values the scope answers to: host:port, and the other loopback spelling
// (localhost <-> 127.0.0.1, localhost <-> [::1]) when listening on loopback. Lowercase.
[[nodiscard]] std::vector<std::string> allowed_hosts(const ListenAddress& address);
// The request's Host header is one of allowed (case-insensitive); an absent one is refused.
[[nodiscard]] bool host_allowed(std::string_view host_header,
                                const std::vector<std::string>& allowed);
// A POST's Origin header: absent is allowed (a non-browser client: the token still guards it),
// present must be "http://" + an allowed host ("null", another site or scheme: refused).
[[nodiscard]] bool origin_allowed(std::optional<std::string_view> origin_header,
                                  const std::vector<std::string>& allowed);

// What the guard looks at in a request.
struct RequestFacts {
  std::string method;                 // GET, POST, ...
  std::string host;                   // the Host header ("" absent)
  std::optional<std::string> origin;  // the Origin header, if present
  std::string token;                  // request_token(...)
  // The guard's headers (Host, Origin, X-Armctl-Token, Authorization) that came more than
  // once: which one counts would be the parser's choice, so none does.
  std::vector<std::string> repeated;
};
// Why the request is refused (answered 403), nullopt if it may go on: every request needs an
// allowed Host, and each guard header at most once; a request that is not GET or HEAD (a
// control) an allowed Origin and the token.
[[nodiscard]] std::optional<std::string> request_refusal(const RequestFacts& request,
                                                         const std::vector<std::string>& allowed,
                                                         std::string_view token);

}  // namespace armctl::scope
