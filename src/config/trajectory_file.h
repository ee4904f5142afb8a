// The trajectory file of the `file` kind: a CSV of samples, and the check that the trajectory
// built from it is smooth enough to track.
//
// Format: one sample a line, the columns
//   t,x,y                    [s], [m], [m]
//   t,x,y,xd,yd,xdd,ydd      the same with ydot [m/s] and yddot [m/s^2]
// comma-separated, spaces around a number allowed. An optional header line names the columns
// exactly so (a first line whose first field has a letter and is not a number is a header);
// lines starting with '#' and blank lines are skipped. At least 4 and at most 100000 samples,
// times strictly increasing with even steps (every step within 1 % of the median step: a file
// is a sampled motion, and an uneven step is almost always a missing or doubled row).
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "model/trajectory.h"

namespace armctl {

inline constexpr std::size_t kMaxTrajectoryFileRows = 100000;
inline constexpr std::size_t kMinTrajectoryFileRows = 4;
inline constexpr double kTrajectoryFileStepTolerance = 0.01;  // relative to the median step

// The samples of text in out (the derivatives NaN for three columns), and if sample_lines is
// given the file's line (1-based, as in the messages) of each sample, for naming a row that a
// later check refuses (Trajectory::file_row_at gives the sample's index among the samples).
// False with error naming the line and what is wrong; out and sample_lines are then cleared:
//   "row 5: expected 3 or 7 numbers, got 4"
//   "row 9: expected 7 numbers (t,x,y,xd,yd,xdd,ydd, as in row 2), got 3"
//   "row 1: the header must be t,x,y or t,x,y,xd,yd,xdd,ydd, not 'time,x,y'"
//   "row 9: x is not a number: 'abc'"          "row 9: y is not finite: 'nan'"
//   "row 9: t is out of range: '1e999'"
//   "row 17: time 0.0100 s is not after the previous row's 0.0100 s (times must increase)"
//   "row 40: time step 0.0200 s differs from the file's 0.0100 s by more than 1 %"
//   "row 100003: more than 100000 samples"     "3 samples: a trajectory file needs at least 4"
[[nodiscard]] bool parse_trajectory_csv(std::string_view text, std::vector<TrajectorySample>& out,
                                        std::string& error,
                                        std::vector<int>* sample_lines = nullptr);

// The built file trajectory sampled at the loop's period [s] over its duration: nullopt if |yddot|
// stays within max_accel_mps2 [m/s^2], else the first stretch above it named by the row of the
// sample nearest its worst tick, and that tick's |yddot|:
//   "row 23: acceleration 41.2 m/s^2 exceeds 20 m/s^2 (the file's samples are too rough to track)"
// The row is the file's line if sample_lines (from parse_trajectory_csv) is given, else the
// sample's index (1-based). nullopt for any kind but file, or a period that is not positive.
[[nodiscard]] std::optional<std::string> check_file_smoothness(
    const Trajectory& trajectory, double period_s, double max_accel_mps2,
    const std::vector<int>& sample_lines = {});

}  // namespace armctl
