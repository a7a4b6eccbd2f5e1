#include "helitrack/control/constrained_mpc.hpp"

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
      solver_(model_.num_moves(), QpSettings(max_iterations)) {
  // H = s H0 for B = s B0, so H'QH = s^2 H0'QH0 and H'QP = s H0'QP: both built once, here.
  const Eigen::MatrixXd qh0 = model_.stacked_state_weight().asDiagonal() * model_.H();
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

BoxQpStatus ConstrainedSubsystemMpc::Solve(bool warm_start) noexcept {
  const Eigen::Index n = moves_.size();
  if (warm_start && has_previous_) {
    // Receding horizon: the previous plan shifted by one move, its last move repeated.
    for (Eigen::Index i = 0; i + m_ < n; ++i) moves_(i) = moves_(i + m_);
  } else {
    moves_.setZero();
  }
  const BoxQpStatus status = solver_.Solve(hessian_, linear_, lower_, upper_, moves_, &info_);
  // Only a feasible plan (the optimum or the capped iterate) seeds the next sample.
  has_previous_ = status == BoxQpStatus::kOptimal || status == BoxQpStatus::kIterationLimit;
  return status;
}

bool ConstrainedSubsystemMpc::FirstMoveAtBound() const noexcept {
  for (int i = 0; i < m_; ++i) {
    if (moves_(i) <= lower_(i) || moves_(i) >= upper_(i)) return true;
  }
  return false;
}

}  // namespace helitrack
