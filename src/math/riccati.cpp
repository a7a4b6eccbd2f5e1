#include "helitrack/math/riccati.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace helitrack {

namespace {
constexpr double kSymmetryTolerance = 1e-12;  // relative to the largest entry
constexpr double kConvergenceTolerance = 1e-14;  // change of H_k per doubling step, relative to max |H_k|
constexpr int kMaxDoublings = 64;

// Schur stability (spectral radius < 1) without an eigen-decomposition: M^(2^k) -> 0 iff rho(M) < 1. Squared up to
// 64 times (a power of 2^64), normalised by max|M| to avoid overflow; a spectral radius >= 1 keeps the normalised
// power from vanishing (it stays of order one or grows).
bool IsSchurStable(Eigen::MatrixXd m) {
  double log_scale = 0.0;  // log of the factor divided out so far: M^(2^k) = exp(log_scale) * m
  for (int k = 0; k < 64; ++k) {
    const double size = m.cwiseAbs().maxCoeff();
    if (!std::isfinite(size)) return false;
    if (size == 0.0) return true;
    // log max|M^(2^k)| = log_scale + log(size): decided once it is far below or far above zero.
    const double log_size = log_scale + std::log(size);
    if (log_size < -30.0) return true;
    if (log_size > 30.0) return false;
    m /= size;
    log_scale = 2.0 * (log_scale + std::log(size));
    m = (m * m).eval();
  }
  return false;  // of order one after 2^64 steps: a mode on the unit circle
}

void RequireSymmetric(const Eigen::MatrixXd& m, const char* name) {
  const double scale = std::max(1.0, m.cwiseAbs().maxCoeff());
  if ((m - m.transpose()).cwiseAbs().maxCoeff() > kSymmetryTolerance * scale) {
    throw std::invalid_argument(std::string("Riccati: ") + name + " must be symmetric");
  }
}
}  // namespace

RiccatiSolution SolveDiscreteRiccati(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, const Eigen::MatrixXd& q,
                                     const Eigen::MatrixXd& r) {
  const Eigen::Index n = a.rows(), m = b.cols();
  if (n < 1 || a.cols() != n || b.rows() != n || m < 1 || q.rows() != n || q.cols() != n || r.rows() != m ||
      r.cols() != m) {
    throw std::invalid_argument("Riccati: inconsistent sizes (A " + std::to_string(a.rows()) + "x" +
                                std::to_string(a.cols()) + ", B " + std::to_string(b.rows()) + "x" +
                                std::to_string(b.cols()) + ")");
  }
  if (!a.allFinite() || !b.allFinite() || !q.allFinite() || !r.allFinite()) {
    throw std::invalid_argument("Riccati: A, B, Q and R must be finite");
  }
  RequireSymmetric(q, "Q");
  RequireSymmetric(r, "R");
  const Eigen::LLT<Eigen::MatrixXd> r_llt(r);
  if (r_llt.info() != Eigen::Success) throw std::invalid_argument("Riccati: R must be positive definite");
  // Positive semidefinite: the pivoted LDL' factorisation of Q has no negative pivot (beyond rounding).
  const Eigen::LDLT<Eigen::MatrixXd> q_ldlt(q);
  if (q_ldlt.vectorD().minCoeff() < -kSymmetryTolerance * std::max(1.0, q.cwiseAbs().maxCoeff())) {
    throw std::invalid_argument("Riccati: Q must be positive semidefinite");
  }

  const Eigen::MatrixXd identity = Eigen::MatrixXd::Identity(n, n);
  Eigen::MatrixXd ak = a;
  Eigen::MatrixXd gk = b * r_llt.solve(b.transpose());
  Eigen::MatrixXd hk = q;
  RiccatiSolution out;
  bool converged = false;
  while (out.iterations < kMaxDoublings && !converged) {
    const Eigen::PartialPivLU<Eigen::MatrixXd> w(identity + gk * hk);  // I + G H is nonsingular for G, H >= 0
    const Eigen::MatrixXd w_inv_a = w.solve(ak);
    const Eigen::MatrixXd w_inv_g = w.solve(gk);
    const Eigen::MatrixXd h_next = hk + ak.transpose() * hk * w_inv_a;
    ++out.iterations;
    if (!h_next.allFinite()) break;  // the cost of an unstabilisable mode grows without bound
    gk = gk + ak * w_inv_g * ak.transpose();
    ak = ak * w_inv_a;
    const double change = (h_next - hk).cwiseAbs().maxCoeff();
    hk = 0.5 * (h_next + h_next.transpose());
    converged = change <= kConvergenceTolerance * std::max(1.0, hk.cwiseAbs().maxCoeff());
  }
  const auto no_solution = [] {
    return std::invalid_argument("Riccati: no stabilising solution ((A, B) not stabilisable or (A, Q) not detectable)");
  };
  if (!converged) throw no_solution();
  out.cost_to_go = hk;
  const Eigen::MatrixXd bt_p = b.transpose() * hk;
  out.gain = (r + bt_p * b).ldlt().solve(bt_p * a);
  // The stabilising solution is the one whose LQR law makes A - BK Schur stable (a marginal mode that Q does not
  // see, e.g. Q = 0, gives a converged P that is not stabilising).
  if (!IsSchurStable(a - b * out.gain)) throw no_solution();
  const Eigen::MatrixXd residual = q + a.transpose() * hk * a - a.transpose() * hk * b * out.gain - hk;
  out.residual = residual.cwiseAbs().maxCoeff() / std::max(1.0, hk.cwiseAbs().maxCoeff());
  return out;
}

}  // namespace helitrack
