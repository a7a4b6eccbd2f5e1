#pragma once
// Prediction of a linear (time-varying input gain) model over the horizon, eq (25), and the unconstrained optimal
// move sequence of eqs (26) and (28). Shared by the outer loop (issue #3) and the constrained MPC (issue #7).
//
// Model, one subsystem:  x(k+i+1|k) = A x(k+i|k) + B(k+i|k) u(k+i|k),  i = 0 .. N2-1,
// moves U = (u(k|k), ..., u(k+NF-1|k)) in R^{NF m}; after NF the input follows BeyondControlHorizon.
// Stacked prediction X = (x(k+1|k), ..., x(k+N2|k)) = P x(k) + H U                                     (eq 25)
// Cost  J = (X - Xr)' Q (X - Xr) + (U - Ur)' R (U - Ur),  Q = diag(q, ..., q), R = r I                 (eq 24)
//       (optionally the last block of Q is a full terminal weight Q_N instead of diag(q): beyond the paper, the
//       LQR cost-to-go of docs/constrained-mpc.md, "Terminal weight")
//         = U' S U + 2 f' U + const,   S = H'QH + R  (the "Hessian" below),  f = H'Q(P x(k) - Xr) - R Ur.
// Minimiser U* = -S^-1 f = S^-1 [H'Q(Xr - P x(k)) + R Ur]                                             (eq 26)
// A box-constrained QP over U (issue #7) uses the same S and f: minimise 1/2 U'(2S)U + (2f)'U.
//
// Construction allocates every matrix; every method marked noexcept works in that storage and never allocates.
#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <optional>
#include <string>

namespace helitrack {

/// What the inputs do after the control horizon N_F (the paper is silent, notes item 5).
enum class BeyondControlHorizon {
  kHoldLastMove,   ///< F~(k+i) = F~(k+N_F-1) for N_F <= i < N_2
  kZeroDeviation,  ///< F~(k+i) = 0 (the input returns to the reference input)
};

/// The longest cost horizon N2 a spec may have: the dense prediction matrices hold N2 x NF blocks, so a horizon far
/// beyond any sample-time choice (the paper's are 5 and 10) is a typing error, not a design.
inline constexpr int kMaxPredictionHorizon = 1000;

/// Shape and weights of one subsystem's prediction problem.
struct PredictionModelSpec {
  Eigen::MatrixXd state_matrix;  ///< A (n x n), constant over the horizon
  int num_inputs = 1;            ///< m
  int cost_horizon = 1;          ///< 1 <= N2 <= kMaxPredictionHorizon
  int control_horizon = 1;       ///< 1 <= NF <= N2
  BeyondControlHorizon beyond_control_horizon = BeyondControlHorizon::kHoldLastMove;
  Eigen::VectorXd state_weight;  ///< q (n), Q = diag(q, ..., q) over the N2 predicted states, q >= 0
  double input_weight = 1.0;     ///< r > 0, R = r I over the NF m moves
  /// Q_N (n x n, symmetric positive semidefinite) weighting the last predicted state x(k+N2|k) instead of
  /// diag(q); empty (the paper) for diag(q) there too.
  Eigen::MatrixXd terminal_state_weight;
};

/// Returns a one-line message naming the first bad field of a spec and its value, or nothing when it is valid.
std::optional<std::string> ValidatePredictionModelSpec(const PredictionModelSpec& spec);

/// P, H of eq (25), the Hessian S = H'QH + R and the linear term f, for one subsystem. The input gains start at zero;
/// set them (SetInputGain / SetConstantInputGain), then call Update() to rebuild H, S and the factorisation of S.
class PredictionModel {
 public:
  /// Throws std::invalid_argument for an invalid spec (message from ValidatePredictionModelSpec).
  explicit PredictionModel(const PredictionModelSpec& spec);

  int num_states() const { return n_; }
  int num_inputs() const { return m_; }
  int cost_horizon() const { return n2_; }
  int control_horizon() const { return nf_; }
  int num_moves() const { return nf_ * m_; }  ///< NF m, the size of U
  BeyondControlHorizon beyond_control_horizon() const { return beyond_; }
  /// Index of the move that drives predicted step i (0 <= i < N2), or -1 when the input deviation there is zero.
  int MoveIndexAtStep(int step) const noexcept;

  /// B(k+step|k), an n x m matrix.
  void SetInputGain(int step, const Eigen::Ref<const Eigen::MatrixXd>& gain) noexcept;
  /// B(k+i|k) = gain for every i (the gain held over the horizon).
  void SetConstantInputGain(const Eigen::Ref<const Eigen::MatrixXd>& gain) noexcept;
  /// Rebuilds H from the gains, then S = H'QH + R and its LDLT factorisation.
  void Update() noexcept;

  const Eigen::MatrixXd& state_matrix() const { return a_; }
  const Eigen::MatrixXd& input_gains() const { return b_; }           ///< B(k+i|k) stacked, (N2 n) x m
  const Eigen::MatrixXd& P() const { return p_; }                     ///< (N2 n) x n, rows A^{i+1}
  const Eigen::MatrixXd& H() const { return h_; }                     ///< (N2 n) x (NF m)
  const Eigen::MatrixXd& Hessian() const { return hessian_; }         ///< S = H'QH + R
  const Eigen::VectorXd& stacked_state_weight() const { return q_; }  ///< diagonal of Q, N2 n (see below)
  double input_weight() const { return r_; }
  /// Q_N, the weight of the last predicted state: diag(q) unless the spec set a terminal weight.
  const Eigen::MatrixXd& terminal_state_weight() const { return qn_; }
  bool has_terminal_weight() const { return has_terminal_; }
  /// Q M for a stacked (N2 n) x k matrix M: diag(q) on every block but the last, Q_N on the last (allocates; for
  /// construction-time products such as H'QH in the scaled-gain and constrained paths).
  Eigen::MatrixXd WeightStates(const Eigen::MatrixXd& stacked) const;

  /// f = H'Q P x0: the linear term when the reference errors of eq (24) are zero (the error model's case).
  void LinearTerm(const Eigen::Ref<const Eigen::VectorXd>& x0, Eigen::Ref<Eigen::VectorXd> f) noexcept;
  /// f = H'Q (P x0 - Xr) - R Ur, the textbook form with the stacked references Xr (N2 n) and Ur (NF m) of eq (24).
  void LinearTerm(const Eigen::Ref<const Eigen::VectorXd>& x0, const Eigen::Ref<const Eigen::VectorXd>& xr,
                  const Eigen::Ref<const Eigen::VectorXd>& ur, Eigen::Ref<Eigen::VectorXd> f) noexcept;

  /// U* = -S^-1 H'Q P x0 (eq 26 with zero reference errors), from the factorisation made by Update().
  void Solve(const Eigen::Ref<const Eigen::VectorXd>& x0, Eigen::Ref<Eigen::VectorXd> moves) noexcept;
  /// U* = S^-1 [H'Q (Xr - P x0) + R Ur], the textbook eq (26)/(28).
  void Solve(const Eigen::Ref<const Eigen::VectorXd>& x0, const Eigen::Ref<const Eigen::VectorXd>& xr,
             const Eigen::Ref<const Eigen::VectorXd>& ur, Eigen::Ref<Eigen::VectorXd> moves) noexcept;

  /// J of eq (24) evaluated through P and H (allocates: for tests and diagnostics, not for the control step).
  double Cost(const Eigen::VectorXd& x0, const Eigen::VectorXd& moves, const Eigen::VectorXd& xr,
              const Eigen::VectorXd& ur) const;

 private:
  int n_, m_, n2_, nf_;
  BeyondControlHorizon beyond_;
  double r_;
  void WeightPredicted() noexcept;  // predicted_ <- Q predicted_

  Eigen::MatrixXd a_, b_, p_, h_, qh_, hessian_, qn_;
  Eigen::VectorXd q_, predicted_, f_, terminal_work_;
  bool has_terminal_ = false;
  Eigen::LDLT<Eigen::MatrixXd> ldlt_;
};

/// The first move when the input gain is a scalar s times a constant B0 over the whole horizon and R = r I
/// (notes item 4, "hold the current value"). Then H = s H0 and, with H0'QH0 = V L V' and G = H0'Q P,
///   U* = -(s^2 H0'QH0 + r I)^-1 s G x0 = -s V diag(1 / (s^2 l_i + r)) V' G x0,
/// so only the first m rows of V and the rows of V'G are kept: O(NF m (n + m)) per sample, no factorisation.
class ScaledGainMpc {
 public:
  /// `unit_model` must hold B(k+i|k) = B0 for every i (SetConstantInputGain(B0) then Update()).
  explicit ScaledGainMpc(const PredictionModel& unit_model);

  int num_states() const { return n_; }
  int num_inputs() const { return m_; }

  /// First move u(k|k) for B(k+i|k) = scale B0 [m values written to `move`; x0 has n values].
  void FirstMove(const double* x0, double scale, double* move) const noexcept;
  /// The first moves of two subsystems with this same model and the same scale (the x and y channels of eqs
  /// (22)-(23) with equal weights): the denominators s^2 l_i + r are shared.
  void FirstMovePair(const double* x0_a, const double* x0_b, double scale, double* move_a,
                     double* move_b) const noexcept;

  const Eigen::VectorXd& eigenvalues() const { return eigenvalues_; }  ///< l_i of H0'QH0 = V L V'

 private:
  template <int kStates>
  void FirstMoves(const double* x0_a, const double* x0_b, double scale, double* move_a, double* move_b) const noexcept;

  int n_, m_, moves_;
  double r_;
  Eigen::VectorXd eigenvalues_;
  // gains_ column (j moves + i) holds V(j, i) (V'G)(i, :)': the first move is
  // u_j = -s sum_i gains_(:, j moves + i)' x0 / (s^2 l_i + r). Stored column-major so each dot product is contiguous.
  Eigen::MatrixXd gains_;
};

}  // namespace helitrack
