#include "helitrack/control/prediction_model.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "helitrack/math/validation.hpp"

namespace helitrack {

std::optional<std::string> ValidatePredictionModelSpec(const PredictionModelSpec& spec) {
  const Eigen::Index n = spec.state_matrix.rows();
  if (n < 1 || spec.state_matrix.cols() != n) {
    return FieldError("state_matrix", "square and non-empty",
                      std::to_string(spec.state_matrix.rows()) + "x" + std::to_string(spec.state_matrix.cols()));
  }
  if (!spec.state_matrix.allFinite()) return FieldError("state_matrix", "finite", "a non-finite entry");
  if (spec.num_inputs < 1) return FieldError("num_inputs", "at least 1", spec.num_inputs);
  if (spec.cost_horizon < 1) return FieldError("cost_horizon", "at least 1", spec.cost_horizon);
  // The dense prediction matrices have N2 x NF blocks: a mistyped horizon must not exhaust memory.
  if (spec.cost_horizon > kMaxPredictionHorizon)
    return FieldError("cost_horizon", "at most " + std::to_string(kMaxPredictionHorizon), spec.cost_horizon);
  if (spec.control_horizon < 1 || spec.control_horizon > spec.cost_horizon) {
    return FieldError("control_horizon", "in [1, cost_horizon = " + std::to_string(spec.cost_horizon) + "]",
                      spec.control_horizon);
  }
  if (spec.state_weight.size() != n) {
    return FieldError("state_weight", std::to_string(n) + " entries",
                      std::to_string(spec.state_weight.size()) + " entries");
  }
  for (Eigen::Index i = 0; i < n; ++i) {
    if (!(std::isfinite(spec.state_weight(i)) && spec.state_weight(i) >= 0.0)) {
      return FieldError(ElementName("state_weight", static_cast<int>(i)), "non-negative and finite",
                        spec.state_weight(i));
    }
  }
  const Eigen::MatrixXd& qn = spec.terminal_state_weight;
  if (qn.size() != 0) {
    if (qn.rows() != n || qn.cols() != n) {
      return FieldError("terminal_state_weight", std::to_string(n) + "x" + std::to_string(n) + " or empty",
                        std::to_string(qn.rows()) + "x" + std::to_string(qn.cols()));
    }
    if (!qn.allFinite()) return FieldError("terminal_state_weight", "finite", "a non-finite entry");
    const double scale = std::max(1.0, qn.cwiseAbs().maxCoeff());
    if ((qn - qn.transpose()).cwiseAbs().maxCoeff() > 1e-12 * scale) {
      return FieldError("terminal_state_weight", "symmetric", "an asymmetric matrix");
    }
    const double min_eigenvalue =
        Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(qn, Eigen::EigenvaluesOnly).eigenvalues()(0);
    if (min_eigenvalue < -1e-12 * scale) {
      return FieldError("terminal_state_weight", "positive semidefinite",
                        "smallest eigenvalue " + FormatNumber(min_eigenvalue));
    }
  }
  // r > 0 keeps S = H'QH + r I positive definite for every input gain, including a zero one.
  if (!(std::isfinite(spec.input_weight) && spec.input_weight > 0.0))
    return FieldError("input_weight", "positive and finite", spec.input_weight);
  return std::nullopt;
}

namespace {
const PredictionModelSpec& Validated(const PredictionModelSpec& spec) {
  if (const auto error = ValidatePredictionModelSpec(spec)) throw std::invalid_argument(*error);
  return spec;
}
}  // namespace

PredictionModel::PredictionModel(const PredictionModelSpec& spec_in)
    : n_(static_cast<int>(Validated(spec_in).state_matrix.rows())),
      m_(spec_in.num_inputs),
      n2_(spec_in.cost_horizon),
      nf_(spec_in.control_horizon),
      beyond_(spec_in.beyond_control_horizon),
      r_(spec_in.input_weight),
      a_(spec_in.state_matrix),
      b_(Eigen::MatrixXd::Zero(n2_ * n_, m_)),
      p_(n2_ * n_, n_),
      h_(Eigen::MatrixXd::Zero(n2_ * n_, nf_ * m_)),
      qh_(n2_ * n_, nf_ * m_),
      hessian_(nf_ * m_, nf_ * m_),
      qn_(spec_in.terminal_state_weight.size() != 0 ? spec_in.terminal_state_weight
                                                     : Eigen::MatrixXd(spec_in.state_weight.asDiagonal())),
      q_(spec_in.state_weight.replicate(n2_, 1)),
      predicted_(n2_ * n_),
      f_(nf_ * m_),
      terminal_work_(n_),
      has_terminal_(spec_in.terminal_state_weight.size() != 0),
      ldlt_(nf_ * m_) {
  // P of eq (25): block i is A^{i+1}; A does not change, so P is built once.
  p_.topRows(n_) = a_;
  for (int i = 1; i < n2_; ++i) p_.middleRows(i * n_, n_).noalias() = a_ * p_.middleRows((i - 1) * n_, n_);
  Update();
}

int PredictionModel::MoveIndexAtStep(int step) const noexcept {
  if (step < nf_) return step;
  return beyond_ == BeyondControlHorizon::kHoldLastMove ? nf_ - 1 : -1;
}

void PredictionModel::SetInputGain(int step, const Eigen::Ref<const Eigen::MatrixXd>& gain) noexcept {
  b_.middleRows(step * n_, n_) = gain;
}

void PredictionModel::SetConstantInputGain(const Eigen::Ref<const Eigen::MatrixXd>& gain) noexcept {
  for (int i = 0; i < n2_; ++i) b_.middleRows(i * n_, n_) = gain;
}

void PredictionModel::Update() noexcept {
  // H of eq (25) by the recursion x(k+i+1) = A x(k+i) + B(k+i) u(k+i): row block i (the prediction of x(k+i+1)) is
  // A times row block i-1, plus B(k+i|k) in the column block of the move that acts at step i.
  h_.topRows(n_).setZero();
  for (int i = 0; i < n2_; ++i) {
    if (i > 0) h_.middleRows(i * n_, n_).noalias() = a_ * h_.middleRows((i - 1) * n_, n_);
    const int j = MoveIndexAtStep(i);
    if (j >= 0) h_.block(i * n_, j * m_, n_, m_) += b_.middleRows(i * n_, n_);
  }
  qh_.noalias() = q_.asDiagonal() * h_;
  if (has_terminal_) qh_.bottomRows(n_).noalias() = qn_ * h_.bottomRows(n_);
  hessian_.noalias() = h_.transpose() * qh_;
  hessian_.diagonal().array() += r_;
  ldlt_.compute(hessian_);
}

void PredictionModel::WeightPredicted() noexcept {
  if (has_terminal_) terminal_work_.noalias() = qn_ * predicted_.tail(n_);
  predicted_.array() *= q_.array();
  if (has_terminal_) predicted_.tail(n_) = terminal_work_;
}

Eigen::MatrixXd PredictionModel::WeightStates(const Eigen::MatrixXd& stacked) const {
  Eigen::MatrixXd out = q_.asDiagonal() * stacked;
  if (has_terminal_) out.bottomRows(n_) = qn_ * stacked.bottomRows(n_);
  return out;
}

void PredictionModel::LinearTerm(const Eigen::Ref<const Eigen::VectorXd>& x0, Eigen::Ref<Eigen::VectorXd> f) noexcept {
  predicted_.noalias() = p_ * x0;
  WeightPredicted();
  f.noalias() = h_.transpose() * predicted_;
}

void PredictionModel::LinearTerm(const Eigen::Ref<const Eigen::VectorXd>& x0,
                                 const Eigen::Ref<const Eigen::VectorXd>& xr,
                                 const Eigen::Ref<const Eigen::VectorXd>& ur, Eigen::Ref<Eigen::VectorXd> f) noexcept {
  predicted_.noalias() = p_ * x0;
  predicted_ -= xr;
  WeightPredicted();
  f.noalias() = h_.transpose() * predicted_;
  f -= r_ * ur;
}

void PredictionModel::Solve(const Eigen::Ref<const Eigen::VectorXd>& x0, Eigen::Ref<Eigen::VectorXd> moves) noexcept {
  LinearTerm(x0, f_);
  f_ = -f_;
  moves = ldlt_.solve(f_);  // eq (26) with zero reference errors: U* = -S^-1 H'Q P x0
}

void PredictionModel::Solve(const Eigen::Ref<const Eigen::VectorXd>& x0, const Eigen::Ref<const Eigen::VectorXd>& xr,
                            const Eigen::Ref<const Eigen::VectorXd>& ur, Eigen::Ref<Eigen::VectorXd> moves) noexcept {
  LinearTerm(x0, xr, ur, f_);
  f_ = -f_;
  moves = ldlt_.solve(f_);  // eq (26): U* = S^-1 [H'Q (Xr - P x0) + R Ur]
}

double PredictionModel::Cost(const Eigen::VectorXd& x0, const Eigen::VectorXd& moves, const Eigen::VectorXd& xr,
                             const Eigen::VectorXd& ur) const {
  const Eigen::VectorXd state_error = p_ * x0 + h_ * moves - xr;
  const Eigen::VectorXd move_error = moves - ur;
  return state_error.dot(WeightStates(state_error).col(0)) + r_ * move_error.squaredNorm();
}

ScaledGainMpc::ScaledGainMpc(const PredictionModel& unit_model)
    : n_(unit_model.num_states()),
      m_(unit_model.num_inputs()),
      moves_(unit_model.num_moves()),
      r_(unit_model.input_weight()) {
  const Eigen::MatrixXd& h0 = unit_model.H();
  const Eigen::MatrixXd qh0 = unit_model.WeightStates(h0);
  const Eigen::MatrixXd h0_q_h0 = h0.transpose() * qh0;  // = S - r I, symmetric positive semidefinite
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(h0_q_h0);
  eigenvalues_ = eig.eigenvalues();
  const Eigen::MatrixXd& v = eig.eigenvectors();
  const Eigen::MatrixXd vtg = v.transpose() * (qh0.transpose() * unit_model.P());  // V' G, G = H0' Q P
  gains_.resize(n_, m_ * moves_);
  for (int j = 0; j < m_; ++j) {
    for (int i = 0; i < moves_; ++i) gains_.col(j * moves_ + i) = v(j, i) * vtg.row(i).transpose();
  }
}

// x0_b / move_b may be null (one subsystem). kStates > 0 fixes n at compile time so the dot products unroll.
template <int kStates>
void ScaledGainMpc::FirstMoves(const double* x0_a, const double* x0_b, double scale, double* move_a,
                               double* move_b) const noexcept {
  const int n = kStates > 0 ? kStates : n_;
  const double s2 = scale * scale;
  const double* g = gains_.data();
  for (int j = 0; j < m_; ++j) {
    double sum_a = 0.0, sum_b = 0.0;
    for (int i = 0; i < moves_; ++i, g += n) {
      const double inverse = 1.0 / (s2 * eigenvalues_(i) + r_);  // diag(1 / (s^2 l_i + r))
      double dot_a = 0.0, dot_b = 0.0;
      for (int c = 0; c < n; ++c) dot_a += g[c] * x0_a[c];
      sum_a += dot_a * inverse;
      if (x0_b != nullptr) {
        for (int c = 0; c < n; ++c) dot_b += g[c] * x0_b[c];
        sum_b += dot_b * inverse;
      }
    }
    move_a[j] = -scale * sum_a;
    if (move_b != nullptr) move_b[j] = -scale * sum_b;
  }
}

void ScaledGainMpc::FirstMove(const double* x0, double scale, double* move) const noexcept {
  if (n_ == 2) {
    FirstMoves<2>(x0, nullptr, scale, move, nullptr);
  } else if (n_ == 4) {  // the 4-state horizontal subsystem of eqs (22)-(23) solved as one problem
    FirstMoves<4>(x0, nullptr, scale, move, nullptr);
  } else {
    FirstMoves<0>(x0, nullptr, scale, move, nullptr);
  }
}

void ScaledGainMpc::FirstMovePair(const double* x0_a, const double* x0_b, double scale, double* move_a,
                                  double* move_b) const noexcept {
  if (n_ == 2) {
    FirstMoves<2>(x0_a, x0_b, scale, move_a, move_b);
  } else if (n_ == 4) {
    FirstMoves<4>(x0_a, x0_b, scale, move_a, move_b);
  } else {
    FirstMoves<0>(x0_a, x0_b, scale, move_a, move_b);
  }
}

}  // namespace helitrack
