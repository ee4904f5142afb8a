// Reading a file on behalf of someone who may read less than this process: the daemon (which
// may run as root) reads `armctl reload FILE`, `start --trajectory FILE` and the trajectory CSV
// such a file names for a control-socket client, and its replies quote those files.
//
// The decision is taken on the file actually opened, not on a path checked beforehand (a
// symlink swapped between a check and the open would otherwise be read). The path is walked
// one component at a time with openat(O_PATH | O_NOFOLLOW) from the root; each directory's
// search permission is checked on its own descriptor before a name is looked up in it; a
// symlink is read (readlinkat) and its target walked the same way, at most kMaxSymlinkHops of
// them; the last component must be a regular file, and the reader's read permission is checked
// on the fstat of the very descriptor that is then read. Every check is on a descriptor whose
// object can no longer change under it, so swapping names while the walk runs can only make
// the walk reach another file, which is then checked itself.
//
// Chosen over switching the thread's fsuid/fsgid/groups to the reader's (setfsuid(2), which
// would let the kernel decide, ACLs included): that needs CAP_SETUID and CAP_SETGID, which a
// daemon running as its own user has not, and would leave two ways to decide. Conservative:
// only the mode bits count (owner, else group, else other; uid 0 readers are never asked
// about), so an ACL or a capability that would grant more is not honoured, and a reader whose
// supplementary groups are not known counts with its primary group alone.
#pragma once

#include <sys/stat.h>
#include <sys/types.h>

#include <string>
#include <vector>

namespace armctl {

// Who a file is read for: the mode bits are checked against these.
struct ReaderIdentity {
  uid_t uid = 0;
  gid_t gid = 0;
  std::vector<gid_t> groups;  // supplementary
  std::string who;            // for messages: "the client (uid 65534)"
  // Read as this process whoever asks, if set: the daemon's own configuration file, which a
  // reload without FILE re-reads as SIGHUP does (what that file names is still read as reader).
  std::string own_file;
};

// More symlinks than this on the way to a file: ELOOP (the kernel's own limit, MAXSYMLINKS).
inline constexpr int kMaxSymlinkHops = 40;

// While one lives, every InputFile this thread opens is opened with open_as(reader) (nested
// reads too: a trajectory CSV a reloaded config names). Scopes nest; the innermost counts.
class ReadOnBehalfOf {
 public:
  explicit ReadOnBehalfOf(ReaderIdentity reader);
  ~ReadOnBehalfOf();
  ReadOnBehalfOf(const ReadOnBehalfOf&) = delete;
  ReadOnBehalfOf& operator=(const ReadOnBehalfOf&) = delete;

 private:
  ReaderIdentity reader_;
  const ReaderIdentity* outer_;
};

// The reader of the innermost ReadOnBehalfOf on this thread, or null (read as this process).
[[nodiscard]] const ReaderIdentity* reading_on_behalf_of() noexcept;

// What open_as found: fd >= 0 (read-only, non-blocking, close-on-exec, no controlling
// terminal), or fd -1 and error (an errno: EACCES when the reader may not, ENOENT, ELOOP, ...),
// or fd -1, error 0 and st the object that is not a regular file (it was never opened).
struct OpenedAs {
  int fd = -1;
  int error = 0;
  struct stat st {};
};

// Opens the regular file at path (absolute; a relative one is EACCES) as reader could.
[[nodiscard]] OpenedAs open_as(const std::string& path, const ReaderIdentity& reader);

// Whether st's mode bits give reader want (4 read, 1 search): owner, else group, else other.
[[nodiscard]] bool mode_permits(const struct stat& st, const ReaderIdentity& reader,
                                unsigned want) noexcept;

}  // namespace armctl
