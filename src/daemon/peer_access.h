// Whether the client on the other end of the control socket could read a file itself. The
// daemon may run as root and so read what its clients cannot; a reload of FILE answers with
// FILE's errors, which quote its lines. So the daemon reads a client's FILE only if the client
// could: its uid, gid and supplementary groups (SO_PEERCRED, /proc/PID/status) against the
// mode bits of the file (read) and of every directory on the way to it (search), for the path
// as given and as resolved through symlinks. Conservative: ACLs and capabilities that would
// grant more are not counted, and a client whose groups cannot be read counts with its
// primary group only.
#pragma once

#include <string>

#include "daemon/control_server.h"

namespace armctl {

// "" if peer may read path; else why not, naming the file and the client's uid.
[[nodiscard]] std::string peer_read_refusal(const PeerCredentials& peer, const std::string& path);

}  // namespace armctl
