// An ArmModel as a text file, so that C++ programs load the arm without Python.
//
// `telesar model export` (or ArmModel.save) writes the file from the MJCF; the
// format is line-based, every number printed with 17 significant digits (an
// exact round trip) and infinite limits as inf / -inf:
//   telesar_arm 1
//   dof <n> / tool_link <k>
//   X_BT <R row-major (9)> <p (3)> / gravity_W <3> [m/s^2]
//   link <joint_name, one word>          (n times, in chain order), then one line each:
//     X_PB <12> / axis_B <3> / anchor_B <3> [m] / q_ref [rad] / mass [kg] / com_B <3> [m] /
//     I_com_B <9> [kg m^2] / armature [kg m^2] / damping [N m s/rad] /
//     friction_loss [N m] / q_min [rad] / q_max [rad] / tau_max [N m]
// One key and its values per line, in this order; blank lines are skipped.
#pragma once

#include <istream>
#include <ostream>
#include <string>

#include "telesar/model.hpp"

namespace telesar {

// Writes model to out (the format above).
void write_arm_model(std::ostream& out, const ArmModel& model);

// Reads a model; throws std::invalid_argument naming the line and the key on
// malformed input, and the ArmModel's own errors on invalid values.
ArmModel read_arm_model(std::istream& in);

// The same for a file path; errors name the file.
void save_arm_model(const std::string& path, const ArmModel& model);
ArmModel load_arm_model(const std::string& path);

}  // namespace telesar
