// The fit's samples (identification/dataset.h): a telemetry row that is no sample of the rig (a
// NaN, a voltage of 1e300 or beyond the configuration's limit, an angle not finite, a trajectory
// clock going back) is refused naming the file and its line, instead of a misleading refusal
// or a theta of 1e295. The run is synthetic (the model's own voltages along two sums of sines),
// read from CSV text as `armctl identify fit` reads a file; a blank line in it shows that the
// line named is the file's, not the row's index.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <initializer_list>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "analysis/telemetry_read.h"
#include "identification/fit.h"
#include "model/dynamics.h"
#include "model/kinematics.h"

namespace armctl {
namespace fit_samples_test {  // unity builds: these helpers' names are this file's own
namespace {

constexpr int kRows = 12000;         // 12 s at 1 kHz
constexpr int kBlankAfterRow = 100;  // the file's line of row i > 100 is i + 3
constexpr int kBadRow = 5000;        // line 5003

// One cell replaced in row `row`: column ("u1", "q2", "t") and its text.
struct Edit {
  int row = -1;
  std::string column;
  std::string text;
};

std::string synthetic_csv(const Edit& edit = {}) {
  const Dynamics dyn(kPaperTheta);
  const Kinematics kin{RigParams{}};
  std::string s = "tick,t,state,q1,q2,y1,y2,yd1,yd2,u1,u2,ec\n";
  constexpr double w[4] = {2 * M_PI * 0.4, 2 * M_PI * 1.1, 2 * M_PI * 0.55, 2 * M_PI * 1.7};
  for (int k = 0; k < kRows; ++k) {
    const double t = k * 1e-3;
    const Vec2 q(0.8 + 0.5 * std::sin(w[0] * t) + 0.2 * std::sin(w[1] * t),
                 1.4 + 0.6 * std::sin(w[2] * t + 1.0) + 0.2 * std::sin(w[3] * t));
    const Vec2 qd(0.5 * w[0] * std::cos(w[0] * t) + 0.2 * w[1] * std::cos(w[1] * t),
                  0.6 * w[2] * std::cos(w[2] * t + 1.0) + 0.2 * w[3] * std::cos(w[3] * t));
    const Vec2 qdd(
        -0.5 * w[0] * w[0] * std::sin(w[0] * t) - 0.2 * w[1] * w[1] * std::sin(w[1] * t),
        -0.6 * w[2] * w[2] * std::sin(w[2] * t + 1.0) - 0.2 * w[3] * w[3] * std::sin(w[3] * t));
    const Vec2 u = dyn.inertia(q) * qdd + dyn.nonlinear_terms(q, qd);
    const Vec2 y = kin.forward(q);
    char cell[8][40];
    std::snprintf(cell[0], sizeof cell[0], "%.6f", t);
    std::snprintf(cell[1], sizeof cell[1], "%.9g", q(0));
    std::snprintf(cell[2], sizeof cell[2], "%.9g", q(1));
    std::snprintf(cell[3], sizeof cell[3], "%.9g", y(0));
    std::snprintf(cell[4], sizeof cell[4], "%.9g", y(1));
    std::snprintf(cell[5], sizeof cell[5], "%.6g", u(0));
    std::snprintf(cell[6], sizeof cell[6], "%.6g", u(1));
    std::string t_text = cell[0], q1 = cell[1], q2 = cell[2], u1 = cell[5], u2 = cell[6];
    if (k == edit.row) {
      if (edit.column == "t") t_text = edit.text;
      if (edit.column == "q1") q1 = edit.text;
      if (edit.column == "q2") q2 = edit.text;
      if (edit.column == "u1") u1 = edit.text;
      if (edit.column == "u2") u2 = edit.text;
    }
    // k,t,Running,q1,q2,y1,y2,yd1,yd2,u1,u2,drops (the reference equal to the tip)
    s += std::to_string(k);
    const std::string y1 = cell[3], y2 = cell[4];
    for (const std::string* part : std::initializer_list<const std::string*>{
             &t_text, &q1, &q2, &y1, &y2, &y1, &y2, &u1, &u2}) {
      s += ',';
      s += *part;
      if (part == &t_text) s += ",Running";
    }
    s += ",0\n";
    if (k == kBlankAfterRow) s += "\n";
  }
  return s;
}

IdentificationOptions quick() {
  IdentificationOptions o;
  o.resolution_draws = 0;
  o.max_condition = std::numeric_limits<double>::infinity();  // the samples are what is tested
  return o;
}

// The IdentifyError of the fit of the run (after reading it as a file is read), "" if none.
std::string fit_refusal(const std::string& csv, const IdentificationOptions& opt = quick()) {
  std::istringstream in(csv);
  const Telemetry run = parse_telemetry_csv(in, "run.csv");
  try {
    (void)identify({run}, opt, Kinematics(RigParams{}));
  } catch (const IdentifyError& e) {
    return e.what();
  }
  return "";
}

TEST(FitSamples, ACleanRunFits) { EXPECT_EQ(fit_refusal(synthetic_csv()), ""); }

TEST(FitSamples, ANanIsRefusedNamingTheFileAndLine) {
  EXPECT_EQ(fit_refusal(synthetic_csv({kBadRow, "u1", "nan"})),
            "run.csv:5003: u1 = nan is not a finite number: not a sample of the rig");
  EXPECT_EQ(fit_refusal(synthetic_csv({kBadRow, "q2", "nan"})),
            "run.csv:5003: q2 = nan is not a finite number: not a sample of the rig");
  EXPECT_EQ(fit_refusal(synthetic_csv({50, "t", "inf"})),
            "run.csv:52: t = inf is not a finite number: not a sample of the rig");
}

TEST(FitSamples, AnAbsurdVoltageIsRefusedNamingTheFileAndLine) {
  EXPECT_EQ(fit_refusal(synthetic_csv({kBadRow, "u1", "1e300"})),
            "run.csv:5003: u1 = 1e+300 is beyond +-10 V (the D/A's range, or limits.u_max_V of "
            "--config): not a sample of the rig");
  // Within the D/A's range, beyond the configuration's limit (fit --config).
  IdentificationOptions limited = quick();
  limited.u_max_V = {10.0, 5.0};
  EXPECT_EQ(fit_refusal(synthetic_csv({kBadRow, "u2", "-7"}), limited),
            "run.csv:5003: u2 = -7 is beyond +-5 V (the D/A's range, or limits.u_max_V of "
            "--config): not a sample of the rig");
}

TEST(FitSamples, AnAbsurdAngleOrABackwardClockIsRefused) {
  EXPECT_EQ(fit_refusal(synthetic_csv({kBadRow, "q1", "1e12"})),
            "run.csv:5003: q1 = 1e+12 is beyond +-1000 rad: not a sample of the rig");
  const std::string back = fit_refusal(synthetic_csv({kBadRow, "t", "1.0"}));
  EXPECT_EQ(back.rfind("run.csv:5003: t = 1 goes back from the previous Running row's 4.999", 0),
            0u)
      << back;
}

}  // namespace
}  // namespace fit_samples_test
}  // namespace armctl
