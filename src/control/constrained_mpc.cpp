#include "helitrack/control/constrained_mpc.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace helitrack {

namespace {
PredictionModel UnitModel(const PredictionModelSpec& spec, const Eigen::MatrixXd& unit_input_gain,
                          int max_iterations) {
  if (max_iterations < 1) {
    throw std::invalid_argument("qp_max_iterations must be >= 1, got " + std::to_string(max_iterations));
  }
  PredictionModel model(spec);  // validates the spec
  if (unit_input_gain.rows() != model.num_states() || unit_input_gain.cols() != model.num_inputs()) {
    throw std::invalid_argument("unit input gain must be " + std::to_string(model.num_states()) + "x" +
                                std::to_string(model.num_inputs()));
  }
  model.SetConstantInputGain(unit_input_gain);
  model.Update();
  return model;
}

BoxQpSettings QpSettings(int max_iterations) {
  BoxQpSettings s;
  s.max_iterations = max_iterations;
  return s;
}
}  // namespace

ConstrainedSubsystemMpc::ConstrainedSubsystemMpc(const PredictionModelSpec& spec,
                                                 const Eigen::MatrixXd& unit_input_gain, int max_iterations)
    : model_(UnitModel(spec, unit_input_gain, max_iterations)),
      m_(model_.num_inputs()),
      r_(model_.input_weight()),
      hessian_(model_.num_moves(), model_.num_moves()),
      linear_(Eigen::VectorXd::Zero(model_.num_moves())),
      lower_(Eigen::VectorXd::Constant(model_.num_moves(), -std::numeric_limits<double>::infinity())),
      upper_(Eigen::VectorXd::Constant(model_.num_moves(), std::numeric_limits<double>::infinity())),
      moves_(Eigen::VectorXd::Zero(model_.num_moves())),
      solver_(model_.num_moves(), QpSettings(max_iterations)),
      disk_reference_(Eigen::VectorXd::Zero(model_.num_moves())),
      rotation_cos_(Eigen::VectorXd::Ones(model_.control_horizon())),
      rotation_sin_(Eigen::VectorXd::Zero(model_.control_horizon())),
      rotated_hessian_(model_.num_moves(), model_.num_moves()),
      rotated_linear_(model_.num_moves()),
      rotated_lower_(model_.num_moves()),
      rotated_upper_(model_.num_moves()),
      rotated_moves_(model_.num_moves()),
      gradient_(model_.num_moves()),
      disk_multiplier_(Eigen::VectorXd::Zero(model_.control_horizon())),
      linearisation_norm_(Eigen::VectorXd::Zero(model_.control_horizon())) {
  // H = s H0 for B = s B0, so H'QH = s^2 H0'QH0 and H'QP = s H0'QP: both built once, here.
  const Eigen::MatrixXd qh0 = model_.WeightStates(model_.H());
  h0_q_h0_ = model_.H().transpose() * qh0;
  h0_q_p_ = qh0.transpose() * model_.P();
  hessian_ = model_.Hessian();
}

void ConstrainedSubsystemMpc::SetScaledProblem(double scale, const Eigen::Ref<const Eigen::VectorXd>& x0) noexcept {
  hessian_ = (scale * scale) * h0_q_h0_;
  hessian_.diagonal().array() += r_;  // S = s^2 H0'QH0 + r I
  linear_.noalias() = h0_q_p_ * x0;
  linear_ *= scale;  // f = s H0'QP x0
}

void ConstrainedSubsystemMpc::SetProblemFromModel(const Eigen::Ref<const Eigen::VectorXd>& x0) noexcept {
  model_.Update();
  hessian_ = model_.Hessian();
  model_.LinearTerm(x0, linear_);
}

void ConstrainedSubsystemMpc::SetMoveBounds(int move, const Eigen::Ref<const Eigen::VectorXd>& lo,
                                            const Eigen::Ref<const Eigen::VectorXd>& hi) noexcept {
  lower_.segment(move * m_, m_) = lo;
  upper_.segment(move * m_, m_) = hi;
}

void ConstrainedSubsystemMpc::SetMoveReference(int move, const Eigen::Ref<const Eigen::VectorXd>& reference) noexcept {
  disk_reference_.segment(move * m_, m_) = reference;
}

void ConstrainedSubsystemMpc::StartPlan(bool warm_start) noexcept {
  const Eigen::Index n = moves_.size();
  if (warm_start && has_previous_) {
    // Receding horizon: the previous plan shifted by one move, its last move repeated.
    for (Eigen::Index i = 0; i + m_ < n; ++i) moves_(i) = moves_(i + m_);
  } else {
    moves_.setZero();
  }
}

namespace {
bool Failed(BoxQpStatus s) { return s == BoxQpStatus::kInfeasible || s == BoxQpStatus::kInvalidInput; }
}  // namespace

double ConstrainedSubsystemMpc::DiskNaturalResidual(double radius) noexcept {
  // ||W - P_disk(W - grad)||_inf over the moves, W_j = r_j + U_j the total force, grad = S U + f: zero exactly at
  // the KKT point of the disk problem (for a move on the circle: grad_j = -lambda_j W_j with lambda_j >= 0).
  gradient_.noalias() = hessian_ * moves_;
  gradient_ += linear_;
  double residual = 0.0;
  for (int j = 0; j < model_.control_horizon(); ++j) {
    const Eigen::Vector2d w = disk_reference_.segment<2>(2 * j) + moves_.segment<2>(2 * j);
    Eigen::Vector2d step = w - gradient_.segment<2>(2 * j);
    const double norm = step.norm();
    if (norm > radius) step *= radius / norm;
    residual = std::max(residual, (w - step).cwiseAbs().maxCoeff());
  }
  return residual;
}

BoxQpStatus ConstrainedSubsystemMpc::SolveDisk(double radius, bool warm_start, int max_passes) noexcept {
  disk_mode_ = true;
  disk_radius_ = radius;
  disk_passes_ = 0;
  disk_violation_ = 0.0;
  const int nf = model_.control_horizon();
  const Eigen::Index n = moves_.size();
  if (m_ != 2 || !(std::isfinite(radius) && radius > 0.0) || max_passes < 1 || !disk_reference_.allFinite()) {
    info_ = BoxQpInfo{};
    has_previous_ = false;
    return BoxQpStatus::kInvalidInput;
  }
  const bool warm = warm_start && has_previous_;
  StartPlan(warm_start);
  if (warm) {  // the multipliers shift with the plan
    for (int j = 0; j + 1 < nf; ++j) disk_multiplier_(j) = disk_multiplier_(j + 1);
  } else {
    disk_multiplier_.setZero();
  }
  const auto total = [&](int j) -> Eigen::Vector2d {
    return disk_reference_.segment<2>(2 * j) + moves_.segment<2>(2 * j);
  };
  const double tolerance = kDiskTolerance * radius;
  int iterations = 0;
  BoxQpStatus status = BoxQpStatus::kOptimal;
  bool converged = false;
  for (int pass = 0; pass < max_passes && !converged; ++pass) {
    // SQP step at the plan U^k, with the constraints c_j(U) = (|r_j + U_j|^2 - rho^2) / 2 <= 0 and multipliers
    // lambda_j: minimise 1/2 U'(S + Lambda)U + (f - Lambda U^k)'U (Lambda = blkdiag(lambda_j I), the Lagrangian's
    // curvature) subject to the linearised constraint t_j'(r_j + U_j) <= (rho^2 + |t_j|^2) / 2, t_j = r_j + U^k_j.
    // In the frame of d_j = t_j / |t_j| this is a bound on one coordinate; the other coordinate and the lower side
    // get the bounds |.| <= rho of the square around the disk (valid for every feasible plan, so they never cut off
    // the optimum, and they keep each step bounded).
    for (int j = 0; j < nf; ++j) {
      const Eigen::Vector2d t = total(j);
      const double norm = t.norm();
      const bool defined = norm > 1e-12 * radius;
      rotation_cos_(j) = defined ? t.x() / norm : 1.0;
      rotation_sin_(j) = defined ? t.y() / norm : 0.0;
      linearisation_norm_(j) = defined ? norm : 0.0;
    }
    // Rotated QP in V = T'U, T = blkdiag(R_j), R_j = [c -s; s c]: S' = T'ST + Lambda (rotation-invariant).
    rotated_hessian_ = hessian_;
    for (int k = 0; k < nf; ++k) {  // S T: columns 2k, 2k+1 times R_k
      const double c = rotation_cos_(k), sn = rotation_sin_(k);
      for (Eigen::Index i = 0; i < n; ++i) {
        const double a = rotated_hessian_(i, 2 * k), b = rotated_hessian_(i, 2 * k + 1);
        rotated_hessian_(i, 2 * k) = c * a + sn * b;
        rotated_hessian_(i, 2 * k + 1) = -sn * a + c * b;
      }
    }
    for (int j = 0; j < nf; ++j) {  // T'(S T): rows 2j, 2j+1 times R_j'
      const double c = rotation_cos_(j), sn = rotation_sin_(j), lambda = disk_multiplier_(j);
      for (Eigen::Index i = 0; i < n; ++i) {
        const double a = rotated_hessian_(2 * j, i), b = rotated_hessian_(2 * j + 1, i);
        rotated_hessian_(2 * j, i) = c * a + sn * b;
        rotated_hessian_(2 * j + 1, i) = -sn * a + c * b;
      }
      rotated_hessian_(2 * j, 2 * j) += lambda;
      rotated_hessian_(2 * j + 1, 2 * j + 1) += lambda;
      const auto rotate_t = [c, sn](double x, double y) { return Eigen::Vector2d(c * x + sn * y, -sn * x + c * y); };
      rotated_moves_.segment<2>(2 * j) = rotate_t(moves_(2 * j), moves_(2 * j + 1));
      rotated_linear_.segment<2>(2 * j) =
          rotate_t(linear_(2 * j), linear_(2 * j + 1)) - lambda * rotated_moves_.segment<2>(2 * j);
      const Eigen::Vector2d ref = rotate_t(disk_reference_(2 * j), disk_reference_(2 * j + 1));
      const double tn = linearisation_norm_(j);
      const double along_max = tn > 0.0 ? 0.5 * (radius * radius + tn * tn) / tn : radius;
      rotated_lower_.segment<2>(2 * j) = Eigen::Vector2d::Constant(-radius) - ref;
      rotated_upper_.segment<2>(2 * j) = Eigen::Vector2d(along_max, radius) - ref;
    }
    const BoxQpStatus pass_status =
        solver_.Solve(rotated_hessian_, rotated_linear_, rotated_lower_, rotated_upper_, rotated_moves_, &info_);
    iterations += info_.iterations;
    ++disk_passes_;
    if (Failed(pass_status)) {
      status = pass_status;
      break;
    }
    if (pass_status == BoxQpStatus::kIterationLimit) status = pass_status;
    // New multipliers: the bound multiplier mu_j of the along coordinate at its upper bound is that of
    // |t_j| d_j'(r_j + U_j) <= ..., so lambda_j = mu_j / |t_j|.
    gradient_.noalias() = rotated_hessian_.selfadjointView<Eigen::Lower>() * rotated_moves_;
    gradient_ += rotated_linear_;
    for (int j = 0; j < nf; ++j) {
      const bool at_upper = rotated_moves_(2 * j) >= rotated_upper_(2 * j);
      const double tn = linearisation_norm_(j);
      disk_multiplier_(j) = at_upper && tn > 0.0 ? std::max(0.0, -gradient_(2 * j)) / tn : 0.0;
    }
    for (int j = 0; j < nf; ++j) {  // U = T V
      const double c = rotation_cos_(j), sn = rotation_sin_(j);
      const double a = rotated_moves_(2 * j), b = rotated_moves_(2 * j + 1);
      moves_(2 * j) = c * a - sn * b;
      moves_(2 * j + 1) = sn * a + c * b;
    }
    disk_violation_ = -radius;
    for (int j = 0; j < nf; ++j) disk_violation_ = std::max(disk_violation_, total(j).norm() - radius);
    disk_residual_ = DiskNaturalResidual(radius);
    // The residual carries the rounding of grad = SU + f, so its tolerance grows with the gradient's scale.
    const double residual_tolerance =
        tolerance + kDiskTolerance * (linear_.cwiseAbs().maxCoeff() +
                                      hessian_.cwiseAbs().maxCoeff() * moves_.cwiseAbs().maxCoeff());
    converged = disk_violation_ <= tolerance && disk_residual_ <= residual_tolerance;
  }
  info_.iterations = iterations;
  if (Failed(status)) {
    has_previous_ = false;
    return status;
  }
  if (converged) {
    // The multipliers of the final plan: grad_j = -lambda_j W_j on the circle (least squares), 0 inside. gradient_
    // holds SU + f from the residual check.
    for (int j = 0; j < nf; ++j) {
      const Eigen::Vector2d w = total(j);
      const bool on_circle = w.norm() >= radius * (1.0 - kDiskTolerance) - tolerance;
      disk_multiplier_(j) = on_circle ? std::max(0.0, -gradient_.segment<2>(2 * j).dot(w) / w.squaredNorm()) : 0.0;
    }
  }
  if (!converged) {
    // Not converged in max_passes: the plan scaled onto the disk, move by move, is feasible.
    for (int j = 0; j < nf; ++j) {
      const Eigen::Vector2d t = total(j);
      const double norm = t.norm();
      if (norm > radius) moves_.segment<2>(2 * j) = t * (radius / norm) - disk_reference_.segment<2>(2 * j);
    }
    status = BoxQpStatus::kIterationLimit;
  }
  info_.status = status;
  has_previous_ = true;
  return status;
}

BoxQpStatus ConstrainedSubsystemMpc::Solve(bool warm_start) noexcept {
  disk_mode_ = false;
  StartPlan(warm_start);
  const BoxQpStatus status = solver_.Solve(hessian_, linear_, lower_, upper_, moves_, &info_);
  // Only a feasible plan (the optimum or the capped iterate) seeds the next sample.
  has_previous_ = status == BoxQpStatus::kOptimal || status == BoxQpStatus::kIterationLimit;
  return status;
}

bool ConstrainedSubsystemMpc::FirstMoveAtBound() const noexcept {
  if (disk_mode_) {
    return (disk_reference_.head(m_) + moves_.head(m_)).norm() >= disk_radius_ * (1.0 - kDiskTolerance);
  }
  for (int i = 0; i < m_; ++i) {
    if (moves_(i) <= lower_(i) || moves_(i) >= upper_(i)) return true;
  }
  return false;
}

}  // namespace helitrack
