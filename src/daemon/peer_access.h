// Who the daemon reads a control-socket client's files as. The daemon may run as root and so
// read what its clients cannot; a reload of FILE answers with FILE's errors, which quote its
// lines. So while it handles a client's reload or `start --trajectory`, every file it reads for
// that request (FILE, and the trajectory CSV FILE names) is opened as the client could open it
// (config/read_as.h: decided on the file actually opened, not on a path checked beforehand):
// the client's uid and gid (SO_PEERCRED) and supplementary groups (/proc/PID/status) against the
// mode bits of the file and of every directory on the way to it. Root and the daemon's own user
// read as the daemon. Conservative: ACLs and capabilities that would grant more are not counted,
// and a client whose groups cannot be read counts with its primary group only.
#pragma once

#include <optional>
#include <string>

#include "config/read_as.h"
#include "daemon/control_server.h"

namespace armctl {

// The reader to read peer's files as; nullopt for root and the daemon's own user, from whom
// nothing the daemon reads is hidden. own_file: read as the daemon whoever asks (the config
// file the daemon runs, for a reload without FILE), or "".
[[nodiscard]] std::optional<ReaderIdentity> peer_reader(const PeerCredentials& peer,
                                                        const std::string& own_file);

}  // namespace armctl
