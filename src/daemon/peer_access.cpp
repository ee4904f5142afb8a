#include "daemon/peer_access.h"

#include <unistd.h>

#include <fstream>
#include <sstream>
#include <vector>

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

}  // namespace

std::optional<ReaderIdentity> peer_reader(const PeerCredentials& peer,
                                          const std::string& own_file) {
  if (peer.uid == 0 || peer.uid == ::geteuid()) return std::nullopt;
  ReaderIdentity r;
  r.uid = peer.uid;
  r.gid = peer.gid;
  r.groups = supplementary_groups(peer);
  r.who = "the client (uid " + std::to_string(peer.uid) + ")";
  r.own_file = own_file;
  return r;
}

}  // namespace armctl
