#include "runtime/telemetry_csv.h"

#include <algorithm>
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

}  // namespace armctl
