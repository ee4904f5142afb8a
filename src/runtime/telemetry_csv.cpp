#include "runtime/telemetry_csv.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

namespace armctl {

namespace {
constexpr const char* kColumns =
    "tick,t,state,fault,config_version,config_applied,q1,q2,y1,y2,yd1,yd2,u1,u2,ec,ec_true,det_j,"
    "omega_d1,omega_d2,theta1,theta2,xi1,xi2,qd1,qd2,qdot_est1,qdot_est2";
constexpr const char* kTimingColumns = ",wake_latency_us,exec_us";
}  // namespace

void write_csv_header(std::FILE* f, bool with_timing) {
  std::fputs(kColumns, f);
  if (with_timing) std::fputs(kTimingColumns, f);
  std::fputc('\n', f);
}

std::size_t csv_header_bytes(bool with_timing) {
  return std::strlen(kColumns) + (with_timing ? std::strlen(kTimingColumns) : 0) + 1;
}

std::size_t format_csv_row(char* buf, const TickRecord& r, bool with_timing) {
  // Leave room for the timing columns and the newline whatever the first part took.
  constexpr std::size_t kMainCap = kCsvRowMaxBytes - 64;
  int n = std::snprintf(buf, kMainCap,
                        "%llu,%.6f,%s,%d,%u,%d,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.6g,%.6g,%.9g,%.9g,"
                        "%.6g,%.6g,%.6g,%.6g,%.6g,%.9g,%.9g,%.9g,%.9g,%.6g,%.6g",
                        static_cast<unsigned long long>(r.tick), r.t_s, to_string(r.state),
                        static_cast<int>(r.fault), r.config_version, r.config_applied ? 1 : 0,
                        r.q[0], r.q[1], r.y[0], r.y[1], r.yd[0], r.yd[1], r.u[0], r.u[1], r.ec_m,
                        r.ec_true_m, r.det_j, r.omega_d[0], r.omega_d[1], r.theta[0], r.theta[1],
                        r.xi[0], r.xi[1], r.qd[0], r.qd[1], r.qdot_est[0], r.qdot_est[1]);
  std::size_t len = std::min<std::size_t>(n < 0 ? 0 : static_cast<std::size_t>(n), kMainCap - 1);
  if (with_timing) {
    n = std::snprintf(buf + len, kCsvRowMaxBytes - len - 1, ",%.3f,%.3f", r.wake_latency_us,
                      r.exec_us);
    len +=
        std::min<std::size_t>(n < 0 ? 0 : static_cast<std::size_t>(n), kCsvRowMaxBytes - len - 2);
  }
  buf[len++] = '\n';
  return len;
}

void write_csv_row(std::FILE* f, const TickRecord& r, bool with_timing) {
  char buf[kCsvRowMaxBytes];
  const std::size_t len = format_csv_row(buf, r, with_timing);
  std::fwrite(buf, 1, len, f);
}

bool is_telemetry_or_empty(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
  if (fd < 0) return false;
  char head[16] = {};
  const ssize_t n = ::read(fd, head, sizeof head - 1);
  ::close(fd);
  if (n == 0) return true;
  // The header's first columns, as write_csv_header writes them.
  return n > 0 && std::strncmp(head, "tick,t,state,", 13) == 0;
}

TelemetrySink open_telemetry_sink(const std::string& path) {
  TelemetrySink sink;
  struct stat st {};
  const bool exists = ::stat(path.c_str(), &st) == 0;
  if (exists && S_ISDIR(st.st_mode)) {
    sink.error = path + ": telemetry path is a directory";
    return sink;
  }
  if (exists && S_ISREG(st.st_mode) && st.st_size > 0 && !is_telemetry_or_empty(path)) {
    sink.error = path +
                 ": exists and is not armctl telemetry (its first line is not the telemetry "
                 "header); refusing to overwrite it";
    return sink;
  }
  const bool stream = exists && !S_ISREG(st.st_mode);
  // O_NONBLOCK always: a FIFO without a reader fails at once (ENXIO) instead of waiting.
  const int flags = O_WRONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY | (stream ? 0 : O_CREAT | O_TRUNC);
  sink.fd = ::open(path.c_str(), flags, 0644);
  if (sink.fd < 0) {
    sink.error = errno == ENXIO ? path +
                                      ": telemetry path is a FIFO with no reader (start the "
                                      "reader first)"
                                : path + ": cannot write telemetry: " + std::strerror(errno);
    return sink;
  }
  struct stat opened {};
  sink.regular = ::fstat(sink.fd, &opened) == 0 && S_ISREG(opened.st_mode);
  if (sink.regular) {
    // A regular file never blocks: blocking writes, so that stdio sees no EAGAIN.
    (void)::fcntl(sink.fd, F_SETFL, ::fcntl(sink.fd, F_GETFL) & ~O_NONBLOCK);
  }
  return sink;
}

}  // namespace armctl
