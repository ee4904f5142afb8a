// The trajectory file of the `file` kind (config/trajectory_file.h): the CSV reader's accepted
// forms and every refusal's exact message, and the smoothness check of the built trajectory.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include "config/trajectory_file.h"
#include "model/trajectory.h"
#include "support/trajectory_checks.h"

namespace armctl {
namespace {

using test::kTrajRig;
using test::traj_config;

// The first error of text, or "" if it parses.
std::string csv_error(const std::string& text) {
  std::vector<TrajectorySample> out;
  std::string error;
  return parse_trajectory_csv(text, out, error) ? "" : error;
}

// n rows "t,x,y" from t = 0 every 10 ms, starting at line first_line of the file's numbering.
std::string csv_rows(int n, int first_index = 0) {
  std::string s;
  for (int i = first_index; i < first_index + n; ++i) {
    std::array<char, 96> line{};
    std::snprintf(line.data(), line.size(), "%.4f,%.6f,%.6f\n", 0.01 * i, 0.1 + 0.001 * i,
                  0.12 - 0.0005 * i);
    s += line.data();
  }
  return s;
}

TEST(TrajectoryFileCsv, ReadsThreeColumnsWithoutAHeader) {
  std::vector<TrajectorySample> out;
  std::vector<int> lines;
  std::string error;
  ASSERT_TRUE(parse_trajectory_csv(csv_rows(5), out, error, &lines)) << error;
  ASSERT_EQ(out.size(), 5u);
  EXPECT_EQ(out[2].t_s, 0.02);
  EXPECT_EQ(out[2].y, Vec2(0.102, 0.119));
  EXPECT_TRUE(std::isnan(out[2].ydot.x()) && std::isnan(out[2].yddot.y()));
  EXPECT_EQ(lines, (std::vector<int>{1, 2, 3, 4, 5}));
}

// A header, comments, blank lines, CRLF, spaces and tabs around numbers, a leading '+'; the
// lines of the samples count every line of the file.
TEST(TrajectoryFileCsv, ReadsAHeaderCommentsBlankLinesAndSevenColumns) {
  const std::string text =
      "# exported by the planner\r\n"
      "t,x,y,xd,yd,xdd,ydd\r\n"
      "\r\n"
      "0.00, 0.1, 0.2, 0.0, 0.0, 0.0, 0.0\r\n"
      "  # a comment after the header\n"
      "0.01,\t0.1,0.2,+0.5,-0.5,1e-1,-2E0\n"
      "0.02,0.1,0.2,0,0,0,0\n"
      "\n"
      "0.03,0.1,0.2,0,0,0,0";  // no final newline
  std::vector<TrajectorySample> out;
  std::vector<int> lines;
  std::string error;
  ASSERT_TRUE(parse_trajectory_csv(text, out, error, &lines)) << error;
  ASSERT_EQ(out.size(), 4u);
  EXPECT_EQ(out[1].ydot, Vec2(0.5, -0.5));
  EXPECT_EQ(out[1].yddot, Vec2(0.1, -2.0));
  EXPECT_EQ(out[3].t_s, 0.03);
  EXPECT_EQ(lines, (std::vector<int>{4, 6, 7, 9}));
  // The three-column header.
  ASSERT_TRUE(parse_trajectory_csv("t, x, y\n" + csv_rows(4), out, error, &lines)) << error;
  EXPECT_EQ(lines.front(), 2);
}

TEST(TrajectoryFileCsv, RefusesAWrongNumberOfColumnsNamingTheRow) {
  EXPECT_EQ(csv_error("# a\n#b\n\n\n0,0.1,0.1,0.2\n" + csv_rows(4, 1)),
            "row 5: expected 3 or 7 numbers, got 4");
  EXPECT_EQ(csv_error("0,0.1\n"), "row 1: expected 3 or 7 numbers, got 2");
  EXPECT_EQ(csv_error("0,1,2,3,4,5,6,7,8,9\n"), "row 1: expected 3 or 7 numbers, got 10");
  EXPECT_EQ(csv_error("# x\n" + csv_rows(3) + "0.03,0.1,0.1,0,0,0,0\n"),
            "row 5: expected 3 numbers (t,x,y, as in row 2), got 7");
  EXPECT_EQ(csv_error("t,x,y,xd,yd,xdd,ydd\n0,0.1,0.1\n"),
            "row 2: expected 7 numbers (t,x,y,xd,yd,xdd,ydd, as the header names), got 3");
  EXPECT_EQ(csv_error(csv_rows(2) + ",,\n"), "row 3: t is not a number: ''");
}

TEST(TrajectoryFileCsv, RefusesAHeaderThatDoesNotNameTheColumns) {
  EXPECT_EQ(csv_error("time,x,y\n" + csv_rows(4)),
            "row 1: the header must be t,x,y or t,x,y,xd,yd,xdd,ydd, not 'time,x,y'");
  EXPECT_EQ(csv_error("# c\nt,x,y,xd,yd\n" + csv_rows(4)),
            "row 2: the header must be t,x,y or t,x,y,xd,yd,xdd,ydd, not 't,x,y,xd,yd'");
  // Only the first line may be a header: a later one is a row that is not numbers.
  EXPECT_EQ(csv_error(csv_rows(2) + "t,x,y\n"), "row 3: t is not a number: 't'");
}

TEST(TrajectoryFileCsv, RefusesAFieldThatIsNotAFiniteNumber) {
  const std::string head = csv_rows(8);  // rows 1..8, t up to 0.07
  EXPECT_EQ(csv_error(head + "0.08,abc,0.1\n"), "row 9: x is not a number: 'abc'");
  EXPECT_EQ(csv_error(head + "0.08,0.1,0.1abc\n"), "row 9: y is not a number: '0.1abc'");
  EXPECT_EQ(csv_error(head + "0.08,0.1,\n"), "row 9: y is not a number: ''");
  EXPECT_EQ(csv_error(head + "0.08,0.1,0.1 0.2\n"), "row 9: y is not a number: '0.1 0.2'");
  EXPECT_EQ(csv_error(head + "0.08,--1,0.1\n"), "row 9: x is not a number: '--1'");
  EXPECT_EQ(csv_error(head + "0.08,+-5,0.1\n"), "row 9: x is not a number: '+-5'");
  EXPECT_EQ(csv_error(head + "0.08,-+5,0.1\n"), "row 9: x is not a number: '-+5'");
  EXPECT_EQ(csv_error(head + "0.08,0.1,nan\n"), "row 9: y is not finite: 'nan'");
  EXPECT_EQ(csv_error(head + "0.08,-inf,0.1\n"), "row 9: x is not finite: '-inf'");
  EXPECT_EQ(csv_error(head + "1e999,0.1,0.1\n"), "row 9: t is out of range: '1e999'");
  EXPECT_EQ(csv_error("t,x,y,xd,yd,xdd,ydd\n0,0.1,0.1,0,0,0,zero\n"),
            "row 2: ydd is not a number: 'zero'");
}

TEST(TrajectoryFileCsv, RefusesTimesThatDoNotIncrease) {
  std::string text = "t,x,y\n# planner output\n" + csv_rows(14);  // rows 3..16, t to 0.13
  EXPECT_EQ(csv_error(text + "0.13,0.1,0.1\n"),
            "row 17: time 0.1300 s is not after the previous row's 0.1300 s (times must "
            "increase)");
  EXPECT_EQ(csv_error(text + "0.05,0.1,0.1\n"),
            "row 17: time 0.0500 s is not after the previous row's 0.1300 s (times must "
            "increase)");
  // Distinct times that would print alike at 4 decimals (0.1000) are printed in full (%.17g).
  EXPECT_EQ(csv_error("0.10001,0,0\n0.100005,0,0\n"),
            "row 2: time 0.100005 s is not after the previous row's 0.10001 s (times must "
            "increase)");
}

TEST(TrajectoryFileCsv, RefusesUnevenTimeSteps) {
  // Row 40 follows row 39 by 20 ms where every other step is 10 ms (a missing row).
  const std::string text = csv_rows(39) + csv_rows(10, 40);
  EXPECT_EQ(csv_error(text),
            "row 40: time step 0.0200 s differs from the file's 0.0100 s by more than 1 %");
  // Within 1 %: accepted (0.0100 and 0.01009).
  EXPECT_EQ(csv_error("0,0,0\n0.01,0,0\n0.02009,0,0\n0.03009,0,0\n"), "");
  EXPECT_EQ(csv_error("0,0,0\n0.01,0,0\n0.02011,0,0\n0.03011,0,0\n0.04011,0,0\n"),
            "row 3: time step 0.0101 s differs from the file's 0.0100 s by more than 1 %");
  // A small step prints with three significant digits.
  EXPECT_EQ(csv_error("0,0,0\n0.0005,0,0\n0.0010,0,0\n0.0020,0,0\n0.0025,0,0\n"),
            "row 4: time step 0.00100 s differs from the file's 0.000500 s by more than 1 %");
}

TEST(TrajectoryFileCsv, RefusesTooFewAndTooManyRows) {
  EXPECT_EQ(csv_error("t,x,y\n" + csv_rows(3)), "3 samples: a trajectory file needs at least 4");
  EXPECT_EQ(csv_error(""), "0 samples: a trajectory file needs at least 4");
  EXPECT_EQ(csv_error("# only a comment\n\n"), "0 samples: a trajectory file needs at least 4");
  EXPECT_EQ(csv_error(csv_rows(4)), "");
  EXPECT_EQ(csv_error(csv_rows(100000)), "");
  EXPECT_EQ(csv_error(csv_rows(100001)), "row 100001: more than 100000 samples");
}

TEST(TrajectoryFileCsv, ClearsItsOutputsOnARefusal) {
  std::vector<TrajectorySample> out(3);
  std::vector<int> lines(3, 7);
  std::string error;
  EXPECT_FALSE(parse_trajectory_csv(csv_rows(2) + "x\n", out, error, &lines));
  EXPECT_TRUE(out.empty());
  EXPECT_TRUE(lines.empty());
}

// The lines of parse_trajectory_csv name file_row_at's sample in the file.
TEST(TrajectoryFileCsv, SampleLinesMapFileRowAtToTheFilesLine) {
  std::vector<TrajectorySample> samples;
  std::vector<int> lines;
  std::string error;
  ASSERT_TRUE(parse_trajectory_csv("t,x,y\n# c\n" + csv_rows(20), samples, error, &lines));
  TrajectoryConfig c = traj_config(TrajectoryKind::kFile);
  c.file.samples = samples;
  const Trajectory tr(c, kTrajRig);
  const int row = tr.file_row_at(0.075);  // the 8th sample, t = 0.07
  EXPECT_EQ(row, 8);
  EXPECT_EQ(lines[row - 1], 10);  // its line: header, comment, then 8
}

// --- smoothness --------------------------------------------------------------------------------

// The paper's circle (|yddot| = v0^2 / r0 = 1.8 m/s^2) sampled every 10 ms as a file with a header
// and a comment (sample i on line i + 3), sample `spike` moved by spike_m in y.
std::string csv_circle(int spike, double spike_m) {
  const CircleTrajectory circle{CircleParams{}};
  std::string s = "t,x,y\n# the paper's circle\n";
  for (int i = 0; i < 200; ++i) {
    Vec2 y = circle.at(0.01 * i).y;
    if (i == spike) y.y() += spike_m;
    std::array<char, 96> line{};
    std::snprintf(line.data(), line.size(), "%.2f,%.17g,%.17g\n", 0.01 * i, y.x(), y.y());
    s += line.data();
  }
  return s;
}

std::optional<std::string> csv_smoothness(const std::string& text, double max_accel) {
  std::vector<TrajectorySample> samples;
  std::vector<int> lines;
  std::string error;
  EXPECT_TRUE(parse_trajectory_csv(text, samples, error, &lines)) << error;
  TrajectoryConfig c = traj_config(TrajectoryKind::kFile);
  c.file.samples = samples;
  return check_file_smoothness(Trajectory(c, kTrajRig), 1e-3, max_accel, lines);
}

TEST(TrajectoryFileSmoothness, ASmoothFilePasses) {
  EXPECT_EQ(csv_smoothness(csv_circle(-1, 0.0), 20.0), std::nullopt);
  EXPECT_EQ(csv_smoothness(csv_circle(-1, 0.0), 1.9),
            std::nullopt);  // 1.8 m/s^2 and the spline's 0.5 %
}

// A spike of delta = 0.5 mm at sample k (t = 0.8 s, line 83) gives the spline's second
// derivatives at its knot and its neighbours about -4.39, 2.78 delta / h^2 (the response of the
// rows (1, 4, 1) to the data's second difference (1, -2, 1) delta / h^2 times 6): 22 and 14 m/s^2
// with the circle's 1.8 beside them. With a 20 m/s^2 limit only the spike's knot exceeds it.
TEST(TrajectoryFileSmoothness, FindsAPlantedSpikesRow) {
  const std::string text = csv_circle(80, 0.5e-3);
  const std::optional<std::string> found = csv_smoothness(text, 20.0);
  std::vector<TrajectorySample> samples;
  std::string error;
  ASSERT_TRUE(parse_trajectory_csv(text, samples, error));
  TrajectoryConfig c = traj_config(TrajectoryKind::kFile);
  c.file.samples = samples;
  const double peak = Trajectory(c, kTrajRig).at(0.8).yddot.norm();
  EXPECT_GT(peak, 20.0);
  std::array<char, 32> value{};
  std::snprintf(value.data(), value.size(), "%.1f", peak);
  EXPECT_EQ(found, std::string("row 83: acceleration ") + value.data() +
                       " m/s^2 exceeds 20 m/s^2 (the file's samples are too rough to track)");
  // A lower limit is first exceeded at the neighbour before the spike (row 82), a stretch of
  // its own: |yddot| falls through the limit between the knots, where it changes sign.
  EXPECT_EQ(csv_smoothness(text, 10.0).value_or("").rfind("row 82: acceleration 1", 0), 0u)
      << csv_smoothness(text, 10.0).value_or("(accepted)");
  // Without the lines, the row is the sample's index (81).
  EXPECT_EQ(
      check_file_smoothness(Trajectory(c, kTrajRig), 1e-3, 20.0).value_or("").rfind("row 81: ", 0),
      0u);
}

TEST(TrajectoryFileSmoothness, AppliesOnlyToTheFileKind) {
  TrajectoryConfig c = traj_config(TrajectoryKind::kCircle);
  EXPECT_EQ(check_file_smoothness(Trajectory(c, kTrajRig), 1e-3, 0.1), std::nullopt);  // 1.8 > 0.1
  c = traj_config(TrajectoryKind::kFile);
  std::vector<TrajectorySample> samples;
  std::string error;
  ASSERT_TRUE(parse_trajectory_csv(csv_circle(-1, 0.0), samples, error));
  c.file.samples = samples;
  EXPECT_EQ(check_file_smoothness(Trajectory(c, kTrajRig), 0.0, 0.1), std::nullopt);
  EXPECT_NE(check_file_smoothness(Trajectory(c, kTrajRig), 1e-3, 0.1), std::nullopt);
}

}  // namespace
}  // namespace armctl
