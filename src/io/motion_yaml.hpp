// Reading one motion of a program from YAML into a MotionSpec (joint names unresolved). Shared
// by read_program (a program file for one model) and the scene reader (a program for several
// robots of an assembly, where each entry also names its robot).
#pragma once

#include <yaml-cpp/yaml.h>

#include <string>
#include <vector>

#include "klimt/trajectory.hpp"

namespace klimt::detail {

/// Reads `entry`, a map with one key (ptp, lin, circ, grip, wait) whose value holds the
/// motion's settings. Keys in `extra` are allowed beside the motion's own (the caller reads
/// them). `noun` names the entry in labels: "FILE:LINE: NOUN INDEX (KIND)".
MotionSpec read_motion_spec(const YAML::Node& entry, int index, const std::string& source,
                            const std::vector<std::string>& extra = {}, const std::string& noun = "motion");

/// A pose {xyz, rpy | quat_wxyz}; `need_xyz`: xyz must be given. Unknown keys are errors.
CartesianGoal yaml_pose(const YAML::Node& n, const std::string& source, const std::string& what,
                        bool need_xyz = true);

}  // namespace klimt::detail
