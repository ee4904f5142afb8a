#include "runtime/telemetry_csv.h"

namespace armctl {

void write_csv_header(std::FILE* f, bool with_timing) {
  std::fputs(
      "tick,t,state,fault,config_version,config_applied,q1,q2,y1,y2,yd1,yd2,u1,u2,ec,ec_true,det_j,"
      "omega_d1,omega_d2,theta1,theta2,xi1,xi2,qd1,qd2,qdot_est1,qdot_est2",
      f);
  if (with_timing) std::fputs(",wake_latency_us,exec_us", f);
  std::fputc('\n', f);
}

void write_csv_row(std::FILE* f, const TickRecord& r, bool with_timing) {
  std::fprintf(f,
               "%llu,%.6f,%s,%d,%u,%d,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.6g,%.6g,%.9g,%.9g,%.6g,"
               "%.6g,%.6g,%.6g,%.6g,%.9g,%.9g,%.9g,%.9g,%.6g,%.6g",
               static_cast<unsigned long long>(r.tick), r.t_s, to_string(r.state),
               static_cast<int>(r.fault), r.config_version, r.config_applied ? 1 : 0, r.q[0],
               r.q[1], r.y[0], r.y[1], r.yd[0], r.yd[1], r.u[0], r.u[1], r.ec_m, r.ec_true_m,
               r.det_j, r.omega_d[0], r.omega_d[1], r.theta[0], r.theta[1], r.xi[0], r.xi[1],
               r.qd[0], r.qd[1], r.qdot_est[0], r.qdot_est[1]);
  if (with_timing) std::fprintf(f, ",%.3f,%.3f", r.wake_latency_us, r.exec_us);
  std::fputc('\n', f);
}

}  // namespace armctl
