// model.theta and plant.theta, once the file is read: each must be an arm (model/
// physical_theta.h), every problem named with the list's position. Internal to the config room.
#pragma once

#include "config/config.h"
#include "config/yaml_reader.h"

namespace armctl::config_yaml {

// plant.theta is checked only where the file gives it (else it is model.theta's copy, whose
// problems are named once, at model.theta).
void check_physical_theta(Reader& r, const YAML::Node& root, const Config& c);

}  // namespace armctl::config_yaml
