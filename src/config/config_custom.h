// The configuration fields whose reading needs more than one value's check (Custom in
// config/schema.h), each read by its own function. Internal to the config room.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "config/config.h"
#include "config/yaml_reader.h"

namespace armctl::config_yaml {

// loop.cpu: "auto", a CPU index or -1.
void read_loop_cpu(Reader& r, const YAML::Node& n, const std::string& path, int& cpu);
// socket.mode: an octal string.
void read_socket_mode(Reader& r, const YAML::Node& n, const std::string& path, unsigned& mode);
// controller.synthetic_velocity.A: 0 < a T < 2 (the forward-Euler filter's stability).
void read_filter_pole(Reader& r, const YAML::Node& parent, const std::string& path, Vec2& a,
                      double period_s);
// hal.comedi. q0_given[i]: encoders[i].q0_deg was in the file.
void read_comedi(Reader& r, const YAML::Node& c, const std::string& p, ComediConfig& comedi,
                 std::array<bool, 2>& q0_given);
// plant.faults, given the backend and the plant's encoder resolution they depend on.
void read_faults(Reader& r, const YAML::Node& n, const std::string& p, const HalConfig& hal,
                 int counts_per_rev, std::vector<InjectedFault>& out);

// trajectory.waypoints.points_m: 2..1000 pairs [x, y] [m].
void read_waypoints(Reader& r, const YAML::Node& n, const std::string& path,
                    std::vector<Vec2>& points);
// trajectory.joint_fourier: {base_hz, offset_deg, sin_deg: [[..], [..]], cos_deg: [[..], [..]]},
// degrees in the file, radians in out.
void read_joint_fourier(Reader& r, const YAML::Node& n, const std::string& path,
                        JointFourierParams& out);

}  // namespace armctl::config_yaml
