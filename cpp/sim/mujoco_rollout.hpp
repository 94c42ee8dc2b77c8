// The MuJoCo closed loop in C++: the Fig. 5 push with no Python in the ticks.
//
// MuJoCo is reached through its C functions by pointer (resolved by the Python
// side from the mujoco wheel's library) and through views into one mjData (the
// numpy arrays' buffers): no MuJoCo header is needed to build, and the core
// stays free of MuJoCo. Each tick does what telesar.sim.ClosedLoop does with a
// MujocoArm: mj_forward, a reading through the plant's SensorModel (encoders,
// velocity filter, F/T noise from a sample table, delay),
// the ControlTick (the controller, then the safety supervisor), then the torque held over
// `substeps` physics steps, or, once the supervisor is disabled, the joint brakes engaged (as
// MujocoArm.brake() engages them) and zero torque.
//
// Threads: the loop runs with the GIL released. One run at a time per rollout
// (a second one throws); while it runs, the state it publishes each tick
// (snapshot()) is the only thing of it another thread may read.
#pragma once

#include <atomic>
#include <cstdint>
#include <mutex>
#include <vector>

#include "pushing_hand.hpp"
#include "sensor_model.hpp"
#include "telesar/control_tick.hpp"

namespace telesar::sim {

// MuJoCo's C API as plain function pointers (mjModel / mjData as void*).
// A physics step is what mj_step does: MuJoCo's checks of qpos and qvel,
// mj_forwardSkip without the sensors (read once per tick, by mj_forward; the
// first step of a tick reuses that mj_forward's position and velocity stages),
// the check of qacc, then the model's integrator: integrate (mj_Euler or
// mj_implicit) or, for RK4, runge_kutta(m, d, 4). A failed check throws
// (where mj_step would reset the mjData and go on).
struct MujocoFunctions {
  void (*forward)(const void* m, void* d) = nullptr;  // mj_forward
  void (*jac_site)(const void* m, const void* d, double* jacp, double* jacr, int site) = nullptr;  // mj_jacSite
  void (*forward_skip)(const void* m, void* d, int skip_stage, int skip_sensor) = nullptr;  // mj_forwardSkip
  void (*integrate)(const void* m, void* d) = nullptr;      // mj_Euler or mj_implicit, or null
  void (*runge_kutta)(const void* m, void* d, int n) = nullptr;  // mj_RungeKutta, if integrate is null
  int stage_vel = 2;                                        // mjSTAGE_VEL
};

// Buffers of one mjData and the indices the loop needs (checked by the caller).
struct MujocoPlant {
  const void* model = nullptr;
  void* data = nullptr;
  int nv = 0;                      // = the arm's dof (one hinge per joint)
  double timestep = 0.0;           // [s] m->opt.timestep
  int substeps = 1;                // physics steps per control period
  int tool_site = 0, hand_body = 0;
  int force_adr = 0, torque_adr = 0;  // sensordata addresses of the F/T sensor
  double* qpos = nullptr;          // (nv,)
  double* qvel = nullptr;          // (nv,)
  const double* qacc = nullptr;    // (nv,)
  double* ctrl = nullptr;          // (nv,) one motor per joint
  double* xfrc_applied = nullptr;  // (nbody, 6)
  const double* sensordata = nullptr;
  const double* site_xpos = nullptr;  // (nsite, 3)
  const double* site_xmat = nullptr;  // (nsite, 9) row-major rotations
  const double* xipos = nullptr;      // (nbody, 3)
  const double* actuator_force = nullptr;  // (nv,)
  const double* noise = nullptr;      // (noise_rows, 6) F/T noise samples, one row per tick
  long noise_rows = 0;
  // The joint brakes: the model's per-dof arrays, and their values with every brake gripping.
  double* dof_frictionloss = nullptr;  // (nv,) mjModel
  double* dof_solref = nullptr;        // (nv, kSolref)
  double* dof_solimp = nullptr;        // (nv, kSolimp)
  static constexpr int kSolref = 2, kSolimp = 5, kBrakeRow = 1 + kSolref + kSolimp;
  std::vector<double> brakes_engaged;  // (nv, kBrakeRow): frictionloss, solref, solimp (MujocoArm.brake_rows)
};

// What the push recorded after the release (t = 0 at the release).
struct PushRecord {
  std::vector<double> t;        // [s]
  std::vector<Vector3d> p_WT;   // [m] true tool positions
  double v0 = 0.0;              // [m/s] tool velocity along the axis at the release
  long ticks = 0;               // control ticks run
  long saturated_ticks = 0;     // ticks with a torque at its limit since the rollout began
  bool timed_out = false;       // the hand never let go before `timeout`
};

// The plant's state at the read of one tick (after its mj_forward), for other threads.
struct RolloutSnapshot {
  double t = 0.0;  // [s]
  long ticks = 0;  // ticks the rollout had completed at this state
  VectorXq q, qd;  // [rad], [rad/s] true joints (nv,)
  Vector3d p_WT = Vector3d::Zero();      // [m] true tool position
  Matrix3d R_WT = Matrix3d::Identity();  // true tool orientation
};

class MujocoRollout {
 public:
  // Marks the rollout as running `what` for its lifetime; throws std::runtime_error,
  // naming what runs, if a run is already under way.
  class Running {
   public:
    Running(MujocoRollout& rollout, const char* what);
    ~Running() { rollout_.running_.store(nullptr); }
    Running(const Running&) = delete;
    Running& operator=(const Running&) = delete;

   private:
    MujocoRollout& rollout_;
  };

  // time: the mjData's current time [s] (kept here as MuJoCo advances it).
  // sensors: the plant's sensor model, used (and advanced) in place.
  MujocoRollout(const MujocoFunctions& mj, const MujocoPlant& plant, SensorModel& sensors, double time);

  // Ticks towards target until the time reaches t_end (within half a period). Returns ticks run.
  long run_until(ControlTick& control, const ImpedanceTarget& target, double t_end);

  // The push: the hand's force from the true tool state, then a tick, until `record` [s]
  // after the release (or until time > timeout [s]).
  PushRecord push(ControlTick& control, const ImpedanceTarget& target, PushingHand& hand, double record,
                  double timeout);

  // One control tick towards target: read, the ControlTick, then its torque held over the
  // period or the brakes.
  const TickResult& tick(ControlTick& control, const ImpedanceTarget& target);
  // The tick in two halves, for a loop that acts between them (the bilateral one): read() the
  // sensors now (mj_forward, a noise row, the SensorModel), then step(tau) holds tau (dof,)
  // [N m] over the control period (`substeps` physics steps).
  const SensorReading& read();
  void step(const VectorXq& tau);
  // The supervisor's brake: every joint brake gripping (from then on), zero torque for one period.
  void brake();
  bool braked() const { return braked_; }
  // The reading the controller saw in the last tick.
  const SensorReading& last_reading() const { return *reading_; }
  const MujocoPlant& plant() const { return plant_; }
  long saturated_ticks() const { return saturated_; }  // since the rollout began

  // What runs now ("run_until", "push", "run_teleop"), or null.
  const char* running() const { return running_.load(); }
  // A copy of the state published at the last tick's read (at construction: the state then).
  RolloutSnapshot snapshot() const;

  // Paced runs: at most `factor` simulated seconds per wall-clock second (0: as fast as
  // possible, the default); a tick that finds itself over 0.1 s behind starts the clock over
  // rather than catching up in a burst. Throws std::invalid_argument unless finite and >= 0.
  void set_pace(double factor);
  double pace() const { return pace_; }
  // Live runs: the noise table read cyclically instead of running out (default: off).
  void set_noise_wrap(bool wrap) { wrap_noise_ = wrap; }

  double time() const { return time_; }
  // The mjData's time [s] again, after something else (Python, another rollout) advanced it.
  void set_time(double time) { time_ = time; }
  double dt() const { return plant_.timestep * plant_.substeps; }  // [s] control period
  long noise_used() const { return noise_used_; }                  // rows of the noise table used

 private:
  void publish();                    // the state now into the snapshot
  void physics_step(bool first);     // one mj_step's worth, MuJoCo's checks throwing
  void hold(const VectorXq& tau, bool reuse_forward);  // tau over the period's physics steps
  void restart_clock();              // the pace's clock from now and time_
  void wait_for_pace();              // sleeps until the wall clock catches up with time_

  MujocoFunctions mj_;
  MujocoPlant plant_;
  SensorModel& sensors_;
  double time_;
  long noise_used_ = 0;
  long saturated_ = 0;
  bool wrap_noise_ = false;
  bool braked_ = false;
  double pace_ = 0.0;                // simulated seconds per wall second (0: unpaced)
  std::int64_t clock_ns_ = 0;        // [ns] CLOCK_MONOTONIC when the pace's clock started
  double clock_t_ = 0.0;             // [s] the plant's time then
  const SensorReading* reading_ = nullptr;
  VectorXq q_, qd_, tau_, zeros_;
  std::vector<double> jacp_;  // (3, nv) row-major
  std::atomic<const char*> running_{nullptr};
  mutable std::mutex snapshot_mutex_;
  RolloutSnapshot snapshot_;
};

}  // namespace telesar::sim
