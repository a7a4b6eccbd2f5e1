#pragma once
// Box-constrained MPC of one outer-loop subsystem (issue #7): the cost J = U'SU + 2f'U + const of eq (24), built by
// the shared prediction module (prediction_model.hpp), minimised over the box lo <= U <= hi by the exact
// active-set solver of math/box_qp.hpp. J/2 = 1/2 U'SU + f'U has the same minimiser, so the QP is passed (S, f).
// Equations, bounds and decisions: docs/constrained-mpc.md.
//
// Two ways to build (S, f) each sample, both allocation-free:
//  - scaled: B(k+i|k) = s B0 over the horizon (the kCurrentMeasurement gain source). Then H = s H0 and
//      S = s^2 H0'QH0 + r I,   f = s H0'QP x0,
//    from H0'QH0 and H0'QP precomputed at construction: O((NF m)^2) per sample, no prediction rebuild.
//  - general: per-step gains set on model() (SetInputGain), then the prediction model's Update() and LinearTerm().
#include <Eigen/Core>

#include "helitrack/control/prediction_model.hpp"
#include "helitrack/math/box_qp.hpp"

namespace helitrack {

class ConstrainedSubsystemMpc {
 public:
  /// `unit_input_gain` is B0 (n x m) of the scaled form. Allocates every buffer; throws std::invalid_argument for
  /// an invalid spec or max_iterations < 1.
  ConstrainedSubsystemMpc(const PredictionModelSpec& spec, const Eigen::MatrixXd& unit_input_gain,
                          int max_iterations);

  int num_inputs() const { return m_; }
  int num_moves() const { return static_cast<int>(moves_.size()); }  ///< NF m

  /// S and f for B(k+i|k) = scale B0 over the horizon (x0: the n error states).
  void SetScaledProblem(double scale, const Eigen::Ref<const Eigen::VectorXd>& x0) noexcept;
  /// The prediction model for per-step gains; call model().SetInputGain(...) for every step, then this.
  PredictionModel& model() { return model_; }
  void SetProblemFromModel(const Eigen::Ref<const Eigen::VectorXd>& x0) noexcept;

  /// Bounds of move j (0 <= j < NF), m values each (lo <= hi).
  void SetMoveBounds(int move, const Eigen::Ref<const Eigen::VectorXd>& lo,
                     const Eigen::Ref<const Eigen::VectorXd>& hi) noexcept;

  /// Solves the QP. warm_start: start from the previous solution shifted by one move (the last move repeated);
  /// otherwise from U = 0. After Reset() the first solve is cold either way.
  BoxQpStatus Solve(bool warm_start) noexcept;
  /// Forgets the previous solution (the warm start).
  void Reset() noexcept { has_previous_ = false; }

  /// True if a coordinate of the first move lies on one of its bounds.
  bool FirstMoveAtBound() const noexcept;

  const Eigen::MatrixXd& hessian() const { return hessian_; }  ///< S (full, symmetric)
  const Eigen::VectorXd& linear_term() const { return linear_; }  ///< f
  const Eigen::VectorXd& lower() const { return lower_; }
  const Eigen::VectorXd& upper() const { return upper_; }
  const Eigen::VectorXd& moves() const { return moves_; }  ///< U after Solve()
  const BoxQpInfo& info() const { return info_; }

 private:
  PredictionModel model_;
  int m_;
  double r_;
  Eigen::MatrixXd h0_q_h0_;  ///< H0'QH0
  Eigen::MatrixXd h0_q_p_;   ///< H0'QP
  Eigen::MatrixXd hessian_;
  Eigen::VectorXd linear_, lower_, upper_, moves_;
  BoxQpSolver solver_;
  BoxQpInfo info_;
  bool has_previous_ = false;
};

}  // namespace helitrack
