#pragma once
// Outer loop of Section III: model predictive control of the translational error model, split into the height
// subsystem (eqs 20-21, 26-27) and the horizontal subsystem (eqs 22-23, 28-29). Output: main-rotor thrust and the
// desired roll and pitch for the attitude loop.
//
// Sign convention (docs/conventions.md): T_M is the thrust magnitude, m Pddot = -T_M R(eta) e3 + m g e3, and
// (F_x, F_y) of eq (16) are the first two components of the body z axis R(eta) e3 in NED.
//
// STATUS: interface fixed; implementation is issue #3 (src/control/outer_loop_mpc.cpp).
#include <Eigen/Core>
#include <memory>

#include "helitrack/control/reference.hpp"
#include "helitrack/control/status.hpp"
#include "helitrack/math/types.hpp"
#include "helitrack/model/parameters.hpp"

namespace helitrack {

/// What the inputs do after the control horizon N_F (the paper is silent, notes item 5).
enum class BeyondControlHorizon {
  kHoldLastMove,   ///< F~(k+i) = F~(k+N_F-1) for N_F <= i < N_2
  kZeroDeviation,  ///< F~(k+i) = 0 (the input returns to the reference input)
};

/// How B(k+i|k) of eqs (21), (23) is filled over the horizon (notes item 4).
enum class InputGainSource {
  kCurrentMeasurement,  ///< hold theta(k), phi(k), T_M(k) over the horizon (default)
  kReference,           ///< use the reference's attitude and thrust
};

/// Settings of one subsystem's MPC. Weights are per predicted step: Q = diag(q, q, ..., q), R = r I.
template <int kStates>
struct SubsystemMpcSettings {
  int cost_horizon = 0;     ///< N_2
  int control_horizon = 0;  ///< N_F <= N_2
  Eigen::Matrix<double, kStates, 1> state_weight = Eigen::Matrix<double, kStates, 1>::Zero();
  double input_weight = 0.0;
};

struct OuterLoopMpcSettings {
  double sample_time_s = 0.05;  ///< Delta t: not in the paper; chosen by the sweep in docs/paper-reproduction.md
  /// Height subsystem, state (z error, w error), input T_M deviation. Section V: N2z = 5, NFz = 3, (20, 15), 0.05.
  SubsystemMpcSettings<2> height{5, 3, Eigen::Vector2d(20.0, 15.0), 0.05};
  /// Horizontal subsystem, state (x, u, y, v) errors, inputs (F_x, F_y) deviations. Section V: 10, 6,
  /// (5, 15, 5, 15), 85.
  SubsystemMpcSettings<4> horizontal{10, 6, Eigen::Vector4d(5.0, 15.0, 5.0, 15.0), 85.0};
  BeyondControlHorizon beyond_control_horizon = BeyondControlHorizon::kHoldLastMove;
  InputGainSource input_gain_source = InputGainSource::kCurrentMeasurement;
  double tilt_max_rad = 0.5;       ///< limit on the commanded tilt before the arcsin of the attitude extraction
  double thrust_min_n = 0.0;       ///< limits applied to the commanded T_M (clip after solve in the paper's MPC)
  double thrust_max_n = 201.105;
};

/// What the outer loop measures: full state feedback, ground velocity as a GPS/INS gives it.
struct TranslationalMeasurement {
  Vec3 position_ned_m = Vec3::Zero();
  Vec3 velocity_ned_mps = Vec3::Zero();  ///< ground velocity Pdot
  Vec3 euler_rad = Vec3::Zero();
};

/// Output of one outer-loop sample.
struct OuterLoopCommand {
  double thrust_main_n = 0.0;        ///< T_M of eq (27) (after its limits)
  Vec3 euler_desired_rad = Vec3::Zero();  ///< (phi_d, theta_d, psi_d)
  double yaw_rate_desired_radps = 0.0;
  Vec2 force_direction = Vec2::Zero();    ///< (F_x, F_y) of eq (29) after the tilt limit
  double thrust_reference_n = 0.0;        ///< T_Mr
  Vec2 force_direction_reference = Vec2::Zero();  ///< (F_xr, F_yr)
  bool thrust_saturated = false;
  bool tilt_saturated = false;
  ControlStatus status = ControlStatus::kOk;
};

/// The outer loop. Construction builds every matrix that does not change (and may allocate); Update() is the
/// per-sample call: no allocation, no throw, deterministic. A non-finite measurement or reference gives
/// kInvalidInput and the safe output (hover thrust m g, level attitude at the reference yaw).
class OuterLoopMpc {
 public:
  OuterLoopMpc(const HelicopterParameters& params, const OuterLoopMpcSettings& settings);
  ~OuterLoopMpc();
  OuterLoopMpc(OuterLoopMpc&&) noexcept;
  OuterLoopMpc& operator=(OuterLoopMpc&&) noexcept;

  ControlStatus Update(const TranslationalMeasurement& measurement, const ReferenceSample& reference,
                       OuterLoopCommand* command) noexcept;
  void Reset() noexcept;

  const OuterLoopMpcSettings& settings() const { return settings_; }

 private:
  struct Impl;
  HelicopterParameters params_;
  OuterLoopMpcSettings settings_;
  std::unique_ptr<Impl> impl_;  // preallocated matrices and workspace, built once at construction
};

}  // namespace helitrack
