#include "config/theta_checks.h"

#include "model/physical_theta.h"

namespace armctl::config_yaml {

namespace {

// section.theta as the file gives it; an undefined node if it does not.
YAML::Node given_theta(const YAML::Node& root, const char* section) {
  const YAML::Node s = root[section];
  if (!s.IsDefined() || !s.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
  return s["theta"];
}

void check_one(Reader& r, const YAML::Node& theta_node, const char* path, const ThetaVector& t) {
  for (const std::string& problem : physical_theta_problems(t)) {
    r.error(theta_node.Mark(), path, problem);
  }
}

}  // namespace

void check_physical_theta(Reader& r, const YAML::Node& root, const Config& c) {
  if (!root.IsMap()) return;
  if (const YAML::Node n = given_theta(root, "model"); n.IsDefined()) {
    check_one(r, n, "model.theta", c.model.theta);
  }
  if (const YAML::Node n = given_theta(root, "plant"); n.IsDefined()) {
    check_one(r, n, "plant.theta", c.plant.theta);
  }
}

}  // namespace armctl::config_yaml
