#pragma once
// Discrete algebraic Riccati equation (DARE)
//
//   P = Q + A'PA - A'PB (R + B'PB)^-1 B'PA
//
// of the infinite-horizon LQR problem min sum_k x_k'Q x_k + u_k'R u_k, x_{k+1} = A x_k + B u_k. Used at
// construction time only, for the LQR terminal weight of the outer-loop MPC (docs/constrained-mpc.md, "Terminal
// weight"): it allocates and may throw.
//
// Method: the structure-preserving doubling algorithm (Chu, Fan, Lin and Wang, 2004), which squares the horizon each
// step (after k steps P equals the cost-to-go of a horizon of 2^k), so it converges quadratically:
//   A_{k+1} = A_k (I + G_k H_k)^-1 A_k,   G_{k+1} = G_k + A_k (I + G_k H_k)^-1 G_k A_k',
//   H_{k+1} = H_k + A_k' H_k (I + G_k H_k)^-1 A_k,   A_0 = A, G_0 = B R^-1 B', H_0 = Q,   P = lim H_k.
#include <Eigen/Core>

namespace helitrack {

struct RiccatiSolution {
  Eigen::MatrixXd cost_to_go;  ///< P, symmetric positive semidefinite (n x n)
  Eigen::MatrixXd gain;        ///< K = (R + B'PB)^-1 B'PA, the LQR law u = -K x (m x n)
  int iterations = 0;          ///< doubling steps
  double residual = 0.0;       ///< max |entry| of the DARE residual, relative to max(1, max |P|)
};

/// Solves the DARE. Requirements: A n x n, B n x m, Q n x n symmetric positive semidefinite, R m x m symmetric
/// positive definite, all finite, (A, B) stabilisable and (A, Q^1/2) detectable (then the stabilising solution
/// exists and is unique). Throws std::invalid_argument naming the violated requirement, including when the
/// iteration does not converge in 64 doubling steps (a horizon of 2^64 steps: not stabilisable/detectable).
RiccatiSolution SolveDiscreteRiccati(const Eigen::MatrixXd& state_matrix, const Eigen::MatrixXd& input_matrix,
                                     const Eigen::MatrixXd& state_weight, const Eigen::MatrixXd& input_weight);

}  // namespace helitrack
