#include "helitrack/control/outer_loop_mpc.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "helitrack/math/riccati.hpp"
#include "helitrack/math/validation.hpp"

namespace helitrack {

std::optional<std::string> ValidateOuterLoopMpcSettings(const OuterLoopMpcSettings& s) {
  if (!(std::isfinite(s.sample_time_s) && s.sample_time_s > 0.0))
    return FieldError("sample_time_s", "positive and finite", s.sample_time_s);
  // The specs are checked without the terminal weight first (a bad horizon or weight is named as such), then the
  // LQR terminal weight's Riccati equation, which has a solution for any vehicle iff every position weight is > 0
  // (detectability of the double integrators; the input gain's scale does not matter).
  OuterLoopMpcSettings paper_terminal = s;
  paper_terminal.terminal_weight = TerminalWeight::kNone;
  const HelicopterParameters any_vehicle;
  if (const auto e = ValidatePredictionModelSpec(HeightPredictionSpec(paper_terminal, any_vehicle))) {
    return "height." + *e;
  }
  if (const auto e = ValidatePredictionModelSpec(HorizontalPredictionSpec(paper_terminal, any_vehicle))) {
    return "horizontal." + *e;
  }
  if (s.terminal_weight == TerminalWeight::kLqr) {
    // The position weights: z in the height subsystem, x and y in the horizontal one (states (x, u, y, v)).
    const struct {
      const char* name;
      double weight;
    } positions[] = {{"height.state_weight[0]", s.height.state_weight(0)},
                     {"horizontal.state_weight[0]", s.horizontal.state_weight(0)},
                     {"horizontal.state_weight[2]", s.horizontal.state_weight(2)}};
    for (const auto& p : positions)
      if (!(p.weight > 0.0)) return FieldError(p.name, "positive with terminal_weight lqr (detectability)", p.weight);
    try {
      HeightPredictionSpec(s, any_vehicle);
    } catch (const std::invalid_argument& e) {
      return FieldError("terminal_weight", "none: the Riccati equation of the height subsystem has no solution",
                        std::string("lqr (") + e.what() + ")");
    }
    try {
      HorizontalPredictionSpec(s, any_vehicle);
    } catch (const std::invalid_argument& e) {
      return FieldError("terminal_weight", "none: the Riccati equation of the horizontal subsystem has no solution",
                        std::string("lqr (") + e.what() + ")");
    }
  }
  if (!(s.tilt_max_rad > 0.0 && s.tilt_max_rad < 0.5 * kPi))
    return FieldError("tilt_max_rad", "in (0, pi/2)", s.tilt_max_rad);
  if (!(std::isfinite(s.thrust_min_n) && s.thrust_min_n >= 0.0))
    return FieldError("thrust_min_n", "non-negative and finite", s.thrust_min_n);
  if (!(std::isfinite(s.thrust_max_n) && s.thrust_max_n > s.thrust_min_n)) {
    return FieldError("thrust_max_n", "finite and greater than thrust_min_n (" + FormatNumber(s.thrust_min_n) + ")", s.thrust_max_n);
  }
  if (s.qp_max_iterations < 1) return FieldError("qp_max_iterations", "at least 1", s.qp_max_iterations);
  if (s.qp_max_disk_passes < 1) return FieldError("qp_max_disk_passes", "at least 1", s.qp_max_disk_passes);
  return std::nullopt;
}

ReferenceInputs ComputeReferenceInputs(const HelicopterParameters& params, const Vec3& acceleration_ned_mps2) noexcept {
  // m a_r = -T_Mr R(eta_r) e3 + m g e3  =>  T_Mr R(eta_r) e3 = m (g e3 - a_r).
  const Vec3 thrust_vector = params.mass_kg * (Vec3(0.0, 0.0, params.gravity_mps2) - acceleration_ned_mps2);
  ReferenceInputs out;
  out.thrust_n = thrust_vector.norm();
  if (!(out.thrust_n > 1e-12 * params.WeightN())) {  // free fall: no direction; keep level (also catches NaN)
    out.thrust_n = std::isfinite(out.thrust_n) ? 0.0 : out.thrust_n;
    return out;
  }
  out.force_direction = thrust_vector.head<2>() / out.thrust_n;
  out.vertical_direction = thrust_vector.z() / out.thrust_n;
  return out;
}

Eigen::Matrix2d HeightErrorStateMatrix(double dt) {
  Eigen::Matrix2d a;
  a << 1.0, dt, 0.0, 1.0;  // eq (20)
  return a;
}

Eigen::Vector2d HeightErrorInputMatrix(double dt, double mass_kg, double cos_theta_cos_phi) {
  return Eigen::Vector2d(0.0, -dt * cos_theta_cos_phi / mass_kg);  // eq (21), zddot = g - c_theta c_phi T_M / m
}

Eigen::Matrix4d HorizontalErrorStateMatrix(double dt) {
  Eigen::Matrix4d a = Eigen::Matrix4d::Identity();
  a(0, 1) = dt;  // eq (22)
  a(2, 3) = dt;
  return a;
}

Eigen::Matrix<double, 4, 2> HorizontalErrorInputMatrix(double dt, double mass_kg, double thrust_n) {
  Eigen::Matrix<double, 4, 2> b = Eigen::Matrix<double, 4, 2>::Zero();
  b(1, 0) = -dt * thrust_n / mass_kg;  // eq (23), xddot = -F_x T_M / m
  b(3, 1) = -dt * thrust_n / mass_kg;  //           yddot = -F_y T_M / m
  return b;
}

namespace {
// P of the DARE for the subsystem's (A, B at hover, diag(q), r I): the cost-to-go of the infinite-horizon LQR.
Eigen::MatrixXd LqrTerminalWeight(const PredictionModelSpec& spec, const Eigen::MatrixXd& hover_input_gain) {
  const Eigen::MatrixXd q = spec.state_weight.asDiagonal();
  const Eigen::MatrixXd r = spec.input_weight * Eigen::MatrixXd::Identity(spec.num_inputs, spec.num_inputs);
  return SolveDiscreteRiccati(spec.state_matrix, hover_input_gain, q, r).cost_to_go;
}
}  // namespace

namespace {
// One subsystem's prediction problem from its settings; `hover_input_gain` is B at hover, used only for the LQR
// terminal weight.
template <int kStates>
PredictionModelSpec SubsystemSpec(const OuterLoopMpcSettings& s, const SubsystemMpcSettings<kStates>& sub,
                                  const Eigen::MatrixXd& state_matrix, const Eigen::MatrixXd& hover_input_gain) {
  PredictionModelSpec spec;
  spec.state_matrix = state_matrix;
  spec.num_inputs = static_cast<int>(hover_input_gain.cols());
  spec.cost_horizon = sub.cost_horizon;
  spec.control_horizon = sub.control_horizon;
  spec.beyond_control_horizon = s.beyond_control_horizon;
  spec.state_weight = sub.state_weight;
  spec.input_weight = sub.input_weight;
  if (s.terminal_weight == TerminalWeight::kLqr) spec.terminal_state_weight = LqrTerminalWeight(spec, hover_input_gain);
  return spec;
}
}  // namespace

PredictionModelSpec HeightPredictionSpec(const OuterLoopMpcSettings& s, const HelicopterParameters& params) {
  return SubsystemSpec(s, s.height, HeightErrorStateMatrix(s.sample_time_s),
                       HeightErrorInputMatrix(s.sample_time_s, params.mass_kg, 1.0));  // c_theta c_phi = 1
}

PredictionModelSpec HorizontalPredictionSpec(const OuterLoopMpcSettings& s, const HelicopterParameters& params) {
  return SubsystemSpec(s, s.horizontal, HorizontalErrorStateMatrix(s.sample_time_s),
                       HorizontalErrorInputMatrix(s.sample_time_s, params.mass_kg, params.WeightN()));  // T_M = m g
}

namespace {
Vec2 LimitTiltSine(const Vec2& force_direction, double limit, bool* saturated) noexcept {
  const double norm = force_direction.norm();
  const bool over = norm > limit;
  if (saturated != nullptr) *saturated = over;
  return over ? Vec2(force_direction * (limit / norm)) : force_direction;
}
}  // namespace

Vec2 LimitTilt(const Vec2& force_direction, double tilt_max_rad, bool* saturated) noexcept {
  // |(F_x, F_y)| is the horizontal part of the unit body z axis: the sine of the tilt.
  return LimitTiltSine(force_direction, std::sin(tilt_max_rad), saturated);
}

Vec2 DesiredRollPitch(const Vec2& f, double yaw_rad) noexcept {
  const double s_psi = std::sin(yaw_rad), c_psi = std::cos(yaw_rad);
  // Eq (16) rotated by -psi_d (notes item 2): s_phi = s_psi F_x - c_psi F_y, s_theta c_phi = c_psi F_x + s_psi F_y,
  // and the unit body z axis gives c_theta c_phi = sqrt(1 - |F|^2). atan2 avoids dividing by c_phi.
  const double sin_phi = std::clamp(s_psi * f.x() - c_psi * f.y(), -1.0, 1.0);
  const double sin_theta_cos_phi = c_psi * f.x() + s_psi * f.y();
  const double cos_theta_cos_phi = std::sqrt(std::max(0.0, 1.0 - f.squaredNorm()));
  return Vec2(std::asin(sin_phi), std::atan2(sin_theta_cos_phi, cos_theta_cos_phi));
}

struct OuterLoopMpc::Impl {
  Impl(const HelicopterParameters& params, const OuterLoopMpcSettings& s)
      : height(HeightPredictionSpec(s, params)),
        horizontal(HorizontalPredictionSpec(s, params)),
        height_fast(UnitGainModel(HeightPredictionSpec(s, params),
                                  HeightErrorInputMatrix(s.sample_time_s, params.mass_kg, 1.0))),
        x_fast(UnitGainModel(ChannelSpec(HorizontalPredictionSpec(s, params), 0),
                             HeightErrorInputMatrix(s.sample_time_s, params.mass_kg, 1.0))),
        y_fast(UnitGainModel(ChannelSpec(HorizontalPredictionSpec(s, params), 2),
                             HeightErrorInputMatrix(s.sample_time_s, params.mass_kg, 1.0))),
        height_moves(height.num_moves()),
        horizontal_moves(horizontal.num_moves()),
        equal_channels(s.horizontal.state_weight.head<2>() == s.horizontal.state_weight.tail<2>()),
        sin_tilt_max(std::sin(s.tilt_max_rad)) {
    if (s.constrained) {
      height_qp = std::make_unique<ConstrainedSubsystemMpc>(HeightPredictionSpec(s, params),
                                                            HeightErrorInputMatrix(s.sample_time_s, params.mass_kg, 1.0),
                                                            s.qp_max_iterations);
      horizontal_qp = std::make_unique<ConstrainedSubsystemMpc>(
          HorizontalPredictionSpec(s, params), HorizontalErrorInputMatrix(s.sample_time_s, params.mass_kg, 1.0),
          s.qp_max_iterations);
    }
  }

  // One horizontal channel, (x, u) or (y, v): with Q diagonal and R = r I the 4-state problem of eqs (22)-(23)
  // separates into two double integrators with input gain -Delta t T_M / m, the same form as the height subsystem.
  // The terminal weight of the decoupled 4-state problem is block diagonal: its channel block serves the channel.
  static PredictionModelSpec ChannelSpec(const PredictionModelSpec& horizontal_spec, int first_state) {
    PredictionModelSpec spec = horizontal_spec;
    spec.state_matrix = horizontal_spec.state_matrix.block(first_state, first_state, 2, 2);
    spec.num_inputs = 1;
    spec.state_weight = horizontal_spec.state_weight.segment<2>(first_state);
    if (spec.terminal_state_weight.size() != 0) {
      spec.terminal_state_weight = horizontal_spec.terminal_state_weight.block(first_state, first_state, 2, 2).eval();
    }
    return spec;
  }

  // B0 = (0, -Delta t / m): the input gain at unit scale (s = c_theta c_phi for height, s = T_M for x and y).
  static ScaledGainMpc UnitGainModel(const PredictionModelSpec& spec, const Eigen::Vector2d& unit_gain) {
    PredictionModel model(spec);
    model.SetConstantInputGain(unit_gain);
    model.Update();
    return ScaledGainMpc(model);
  }

  PredictionModel height, horizontal;         // textbook path: H, S rebuilt every sample
  ScaledGainMpc height_fast, x_fast, y_fast;  // fast path, built once
  Eigen::VectorXd height_moves, horizontal_moves;
  bool equal_channels;  // same x and y weights: one factorisation serves both channels
  double sin_tilt_max;
  // Constrained path (issue #7), built only when settings.constrained.
  std::unique_ptr<ConstrainedSubsystemMpc> height_qp, horizontal_qp;
};

namespace {
const HelicopterParameters& ValidatedParameters(const HelicopterParameters& p) {
  if (const auto e = ValidateParameters(p)) throw std::invalid_argument("OuterLoopMpc parameters: " + *e);
  return p;
}
const OuterLoopMpcSettings& ValidatedSettings(const OuterLoopMpcSettings& s) {
  if (const auto e = ValidateOuterLoopMpcSettings(s)) throw std::invalid_argument("OuterLoopMpc settings: " + *e);
  return s;
}

bool AllFinite(const TranslationalMeasurement& m, const ReferenceSample& r) {
  return m.position_ned_m.allFinite() && m.velocity_ned_mps.allFinite() && m.euler_rad.allFinite() &&
         r.position_ned_m.allFinite() && r.velocity_ned_mps.allFinite() && r.acceleration_ned_mps2.allFinite() &&
         r.jerk_ned_mps3.allFinite() && std::isfinite(r.yaw_rad) && std::isfinite(r.yaw_rate_radps);
}

bool AllFinite(const OuterLoopCommand& c) {
  return std::isfinite(c.thrust_main_n) && c.euler_desired_rad.allFinite() && std::isfinite(c.yaw_rate_desired_radps) &&
         c.force_direction.allFinite() && std::isfinite(c.thrust_reference_n) &&
         c.force_direction_reference.allFinite();
}

void WriteSafeOutput(const HelicopterParameters& p, const ReferenceSample& reference, OuterLoopCommand* c) {
  *c = OuterLoopCommand{};
  c->thrust_main_n = p.WeightN();
  c->thrust_reference_n = p.WeightN();
  c->euler_desired_rad = Vec3(0.0, 0.0, std::isfinite(reference.yaw_rad) ? reference.yaw_rad : 0.0);
  c->status = ControlStatus::kInvalidInput;
}
}  // namespace

OuterLoopMpc::OuterLoopMpc(const HelicopterParameters& params, const OuterLoopMpcSettings& settings)
    : params_(ValidatedParameters(params)),
      settings_(ValidatedSettings(settings)),
      impl_(std::make_unique<Impl>(params_, settings_)) {}

OuterLoopMpc::~OuterLoopMpc() = default;
OuterLoopMpc::OuterLoopMpc(OuterLoopMpc&&) noexcept = default;
OuterLoopMpc& OuterLoopMpc::operator=(OuterLoopMpc&&) noexcept = default;

void OuterLoopMpc::Reset() noexcept {
  if (impl_ && impl_->height_qp) {
    impl_->height_qp->Reset();
    impl_->horizontal_qp->Reset();
  }
}

const ConstrainedSubsystemMpc* OuterLoopMpc::height_qp() const { return impl_ ? impl_->height_qp.get() : nullptr; }
const ConstrainedSubsystemMpc* OuterLoopMpc::horizontal_qp() const {
  return impl_ ? impl_->horizontal_qp.get() : nullptr;
}

namespace {
// The worse of two QP outcomes for the loop: invalid > infeasible > iteration limit > optimal.
BoxQpStatus WorseQp(BoxQpStatus a, BoxQpStatus b) {
  const auto rank = [](BoxQpStatus s) {
    switch (s) {
      case BoxQpStatus::kOptimal: return 0;
      case BoxQpStatus::kIterationLimit: return 1;
      case BoxQpStatus::kInfeasible: return 2;
      case BoxQpStatus::kInvalidInput: return 3;
    }
    return 3;
  };
  return rank(a) >= rank(b) ? a : b;
}
}  // namespace

ControlStatus OuterLoopMpc::Update(const TranslationalMeasurement& measurement, const ReferenceSample& reference,
                                   OuterLoopCommand* command) noexcept {
  if (command == nullptr) return ControlStatus::kInvalidInput;
  if (!impl_ || !AllFinite(measurement, reference)) {  // a moved-from controller has no storage
    WriteSafeOutput(params_, reference, command);
    return command->status;
  }
  Impl& w = *impl_;
  const OuterLoopMpcSettings& s = settings_;
  const double dt = s.sample_time_s, mass = params_.mass_kg;
  const ReferenceInputs ff = ComputeReferenceInputs(params_, reference.acceleration_ned_mps2);

  // Error states xi~ = xi - xi_r of eq (18): height (z, w), horizontal (x, u, y, v).
  const Vec3 dp = measurement.position_ned_m - reference.position_ned_m;
  const Vec3 dv = measurement.velocity_ned_mps - reference.velocity_ned_mps;
  const Eigen::Vector2d xi_z(dp.z(), dv.z());
  const Eigen::Vector4d xi_xy(dp.x(), dv.x(), dp.y(), dv.y());
  const double cos_theta_cos_phi = std::cos(measurement.euler_rad.x()) * std::cos(measurement.euler_rad.y());

  // The reference errors of eq (24) (xi_r-hat, F_r-hat) are differences of reference errors, identically zero for
  // the error model, so eqs (26) and (28) reduce to U* = -S^-1 H'Q P xi~(k).
  double thrust_deviation = 0.0;
  Vec2 force_deviation = Vec2::Zero();
  double thrust = 0.0;
  const auto clip_thrust = [&](double t) { return std::clamp(t, s.thrust_min_n, s.thrust_max_n); };

  BoxQpStatus qp_status = BoxQpStatus::kOptimal;
  bool thrust_bound_active = false, tilt_bound_active = false;
  if (s.constrained) {
    // Issue #7: eq (24) minimised over the box on every move of the control horizons, in error coordinates
    // T~ = T_M - T_Mr, F~ = F - F_r (docs/constrained-mpc.md). The shifted bounds lo - ref <= hi - ref are never
    // crossed (rounding is monotone), so the box is non-empty even when the reference input lies outside it.
    ConstrainedSubsystemMpc& hq = *w.height_qp;
    ConstrainedSubsystemMpc& xyq = *w.horizontal_qp;
    const bool by_reference = s.input_gain_source == InputGainSource::kReference;
    if (by_reference) {
      for (int i = 0; i < hq.model().cost_horizon(); ++i) {
        const ReferenceInputs ff_i = ComputeReferenceInputs(params_, reference.acceleration_ned_mps2 +
                                                                         (i * dt) * reference.jerk_ned_mps3);
        hq.model().SetInputGain(i, HeightErrorInputMatrix(dt, mass, ff_i.vertical_direction));
        if (i < hq.model().control_horizon()) {
          hq.SetMoveBounds(i, Eigen::Matrix<double, 1, 1>(s.thrust_min_n - ff_i.thrust_n),
                           Eigen::Matrix<double, 1, 1>(s.thrust_max_n - ff_i.thrust_n));
        }
      }
      hq.SetProblemFromModel(xi_z);
    } else {
      for (int i = 0; i < hq.model().control_horizon(); ++i) {
        hq.SetMoveBounds(i, Eigen::Matrix<double, 1, 1>(s.thrust_min_n - ff.thrust_n),
                         Eigen::Matrix<double, 1, 1>(s.thrust_max_n - ff.thrust_n));
      }
      hq.SetScaledProblem(cos_theta_cos_phi, xi_z);
    }
    qp_status = hq.Solve(s.qp_warm_start);
    thrust_deviation = hq.moves()(0);
    thrust_bound_active = hq.FirstMoveAtBound();
    thrust = clip_thrust(ff.thrust_n + thrust_deviation);  // eq (27); the clip only absorbs rounding here

    const Vec2 unit_box(w.sin_tilt_max, w.sin_tilt_max);
    const bool disk = s.tilt_constraint == TiltConstraint::kDisk;
    // Move i's reference force direction F_r: as a disk centre (kDisk) or as the shift of the square (kBox).
    const auto set_tilt_bound = [&](int i, const Vec2& reference_direction) {
      if (disk) {
        xyq.SetMoveReference(i, reference_direction);
      } else {
        xyq.SetMoveBounds(i, Vec2(-unit_box - reference_direction), Vec2(unit_box - reference_direction));
      }
    };
    if (by_reference) {
      for (int i = 0; i < xyq.model().cost_horizon(); ++i) {
        const ReferenceInputs ff_i = ComputeReferenceInputs(params_, reference.acceleration_ned_mps2 +
                                                                         (i * dt) * reference.jerk_ned_mps3);
        xyq.model().SetInputGain(i, HorizontalErrorInputMatrix(dt, mass, ff_i.thrust_n));
        if (i < xyq.model().control_horizon()) set_tilt_bound(i, ff_i.force_direction);
      }
      xyq.SetProblemFromModel(xi_xy);
    } else {
      for (int i = 0; i < xyq.model().control_horizon(); ++i) set_tilt_bound(i, ff.force_direction);
      xyq.SetScaledProblem(thrust, xi_xy);
    }
    const BoxQpStatus xy_status = disk ? xyq.SolveDisk(w.sin_tilt_max, s.qp_warm_start, s.qp_max_disk_passes)
                                       : xyq.Solve(s.qp_warm_start);
    qp_status = WorseQp(qp_status, xy_status);
    force_deviation = xyq.moves().head<2>();
    tilt_bound_active = xyq.FirstMoveAtBound();
  } else if (s.input_gain_source == InputGainSource::kReference) {
    for (int i = 0; i < std::max(w.height.cost_horizon(), w.horizontal.cost_horizon()); ++i) {
      const Vec3 accel = reference.acceleration_ned_mps2 + (i * dt) * reference.jerk_ned_mps3;
      const ReferenceInputs ff_i = ComputeReferenceInputs(params_, accel);
      if (i < w.height.cost_horizon())
        w.height.SetInputGain(i, HeightErrorInputMatrix(dt, mass, ff_i.vertical_direction));
      if (i < w.horizontal.cost_horizon())
        w.horizontal.SetInputGain(i, HorizontalErrorInputMatrix(dt, mass, ff_i.thrust_n));
    }
    w.height.Update();
    w.height.Solve(xi_z, w.height_moves);
    thrust_deviation = w.height_moves(0);
    thrust = clip_thrust(ff.thrust_n + thrust_deviation);  // eq (27)
    w.horizontal.Update();
    w.horizontal.Solve(xi_xy, w.horizontal_moves);
    force_deviation = w.horizontal_moves.head<2>();
  } else if (s.solver == OuterLoopSolver::kTextbook) {
    w.height.SetConstantInputGain(HeightErrorInputMatrix(dt, mass, cos_theta_cos_phi));
    w.height.Update();
    w.height.Solve(xi_z, w.height_moves);
    thrust_deviation = w.height_moves(0);
    thrust = clip_thrust(ff.thrust_n + thrust_deviation);  // eq (27)
    w.horizontal.SetConstantInputGain(HorizontalErrorInputMatrix(dt, mass, thrust));
    w.horizontal.Update();
    w.horizontal.Solve(xi_xy, w.horizontal_moves);
    force_deviation = w.horizontal_moves.head<2>();
  } else {
    w.height_fast.FirstMove(xi_z.data(), cos_theta_cos_phi, &thrust_deviation);
    thrust = clip_thrust(ff.thrust_n + thrust_deviation);  // eq (27)
    if (w.equal_channels) {
      w.x_fast.FirstMovePair(xi_xy.data(), xi_xy.data() + 2, thrust, &force_deviation.x(), &force_deviation.y());
    } else {
      w.x_fast.FirstMove(xi_xy.data(), thrust, &force_deviation.x());
      w.y_fast.FirstMove(xi_xy.data() + 2, thrust, &force_deviation.y());
    }
  }

  OuterLoopCommand& c = *command;
  c.thrust_main_n = thrust;
  c.thrust_saturated = thrust != ff.thrust_n + thrust_deviation;
  c.thrust_reference_n = ff.thrust_n;
  c.force_direction_reference = ff.force_direction;
  c.force_direction =
      LimitTiltSine(ff.force_direction + force_deviation, w.sin_tilt_max, &c.tilt_saturated);  // eq (29)
  const Vec2 roll_pitch = DesiredRollPitch(c.force_direction, reference.yaw_rad);
  c.euler_desired_rad = Vec3(roll_pitch.x(), roll_pitch.y(), reference.yaw_rad);
  c.yaw_rate_desired_radps = reference.yaw_rate_radps;
  c.thrust_saturated = c.thrust_saturated || thrust_bound_active;
  c.tilt_saturated = c.tilt_saturated || tilt_bound_active;
  c.status = (c.thrust_saturated || c.tilt_saturated) ? ControlStatus::kSaturated : ControlStatus::kOk;
  if (qp_status == BoxQpStatus::kIterationLimit) {
    c.status = ControlStatus::kSolverIterationLimit;  // the output is the capped QP's feasible iterate
  } else if (qp_status == BoxQpStatus::kInfeasible || qp_status == BoxQpStatus::kInvalidInput) {
    WriteSafeOutput(params_, reference, command);
    c.status = qp_status == BoxQpStatus::kInfeasible ? ControlStatus::kInfeasible : ControlStatus::kInvalidInput;
    return c.status;
  }
  if (!AllFinite(c)) WriteSafeOutput(params_, reference, command);  // overflow from huge but finite inputs
  return c.status;
}

}  // namespace helitrack
