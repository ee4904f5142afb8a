#include "daemon/peer_access.h"

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <climits>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <sstream>
#include <vector>

#include "config/input_file.h"

namespace armctl {

namespace {

// The peer's supplementary groups from /proc/PID/status, if that process is still the
// peer (same real uid); empty otherwise.
std::vector<gid_t> supplementary_groups(const PeerCredentials& peer) {
  std::ifstream in("/proc/" + std::to_string(peer.pid) + "/status");
  std::string line;
  bool same_uid = false;
  std::vector<gid_t> groups;
  while (std::getline(in, line)) {
    const auto colon = line.find(':');
    if (colon == std::string::npos) continue;
    std::istringstream fields(line.substr(colon + 1));
    const std::string key = line.substr(0, colon);
    if (key == "Uid") {
      unsigned long real = 0;  // the first of real, effective, saved, filesystem
      same_uid = static_cast<bool>(fields >> real) && real == peer.uid;
    } else if (key == "Groups") {
      unsigned long g = 0;
      while (fields >> g) groups.push_back(static_cast<gid_t>(g));
    }
  }
  if (!same_uid) groups.clear();  // not the peer any more (it exited, the PID was reused)
  return groups;
}

// Mode bits for the peer: owner, else group, else other. want: 4 read, 1 search.
bool permits(const struct stat& st, const PeerCredentials& peer, const std::vector<gid_t>& groups,
             unsigned want) {
  unsigned bits = st.st_mode & 07;
  if (st.st_uid == peer.uid) {
    bits = (st.st_mode >> 6) & 07;
  } else if (st.st_gid == peer.gid ||
             std::find(groups.begin(), groups.end(), st.st_gid) != groups.end()) {
    bits = (st.st_mode >> 3) & 07;
  }
  return (bits & want) == want;
}

// Every directory from / down to path's parent may be searched, and path read.
bool path_readable(const std::string& abs, const PeerCredentials& peer,
                   const std::vector<gid_t>& groups) {
  struct stat st {};
  for (std::size_t slash = abs.find('/', 1);; slash = abs.find('/', slash + 1)) {
    const std::string dir = slash == std::string::npos ? std::string() : abs.substr(0, slash);
    const std::string check = slash == std::string::npos ? abs : (dir.empty() ? "/" : dir);
    if (::stat(check.c_str(), &st) != 0) return false;
    if (slash == std::string::npos) return permits(st, peer, groups, 4);
    if (!permits(st, peer, groups, 1)) return false;
  }
}

}  // namespace

std::string peer_read_refusal(const PeerCredentials& peer, const std::string& path) {
  std::string refusal = printable(path) + ": the client (uid " + std::to_string(peer.uid) +
                        ") may not read this file; nothing was read";
  // The daemon's own user, or root: nothing the daemon reads is hidden from them.
  if (peer.uid == 0 || peer.uid == ::geteuid()) return "";
  if (path.empty() || path.front() != '/') return refusal;  // armctl sends absolute paths
  const std::vector<gid_t> groups = supplementary_groups(peer);
  if (!path_readable(path, peer, groups)) return refusal;
  // Through its symlinks too: the file really read, and the directories on the way to it.
  std::unique_ptr<char, decltype(&std::free)> real(::realpath(path.c_str(), nullptr), &std::free);
  if (!real || !path_readable(real.get(), peer, groups)) return refusal;
  return "";
}

}  // namespace armctl
