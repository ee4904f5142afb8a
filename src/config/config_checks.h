// The checks across keys, once every key of a file has been read: the trajectory within reach,
// the workspace, the joint limits and the |det J| floor, feasible for the model's inverse
// dynamics, and the start posture within the limits. Internal to the config room.
#pragma once

#include "config/config.h"
#include "config/yaml_reader.h"

namespace armctl::config_yaml {

void validate_whole(Reader& r, const YAML::Node& root, const Config& c);
// The same, the trajectory's checks reported through tr against troot: the file the trajectory
// section came from (`armctl start --trajectory`).
void validate_whole(Reader& r, const YAML::Node& root, Reader& tr, const YAML::Node& troot,
                    const Config& c);
// socket.path fits a sockaddr_un (107 characters and the NUL) and holds no NUL byte.
void check_socket_path(Reader& r, const YAML::Node& root, const Config& c);

}  // namespace armctl::config_yaml
