// External wrench on the tool from a wrist force/torque sensor.
//
// The sensor S sits on the tool link, between it and a rigid hand that
// carries the tool. It measures the wrench the link exerts on the hand
// ([force [N]; torque about S [N m]] in S axes, MuJoCo's force/torque sensor
// convention). The hand's own weight and inertia beyond the sensor are
// removed by Newton-Euler on the hand:
//   f_ext = m_h (a_c - g) - f_S
//   t_ext(T) = I_c alpha + w x I_c w - t_S - (p_S - p_c) x f_S - (p_T - p_c) x f_ext
// with a_c, alpha, w the hand's motion from (q, qd, qdd).
// Argument sizes and data are checked in debug builds (telesar/assert.hpp).
#pragma once

#include "telesar/model.hpp"

namespace telesar {

// Where the sensor is and what lies beyond it (constants, SI units).
struct WristSensor {
  Pose X_BS;                            // sensor frame in the tool link's body frame
  double hand_mass = 0.0;               // [kg] everything beyond the sensor
  Vector3d hand_com_S = Vector3d::Zero();      // [m] its com, in S
  Matrix3d hand_I_com_S = Matrix3d::Zero();    // [kg m^2] its inertia about the com, S axes
};

// Validates a sensor for a model (std::invalid_argument naming the field).
void check_wrist_sensor(const WristSensor& sensor);

// F_ext_WT (6,): [force [N]; torque about the tool origin [N m]] in W, exerted
// by the environment on the tool, from the reading wrench_S (6,) [f_S; t_S].
// qd, qdd: size dof (qdd: the joint accelerations to assume, e.g. the last
// command). Requires forward_kinematics(q); overwrites the motion fields.
Vector6d estimate_external_wrench(const ArmModel& model, const WristSensor& sensor, ArmData& data, const VectorXq& qd,
                                  const VectorXq& qdd, const Vector6d& wrench_S);

}  // namespace telesar
