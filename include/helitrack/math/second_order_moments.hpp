#pragma once
// Mean and covariance of a smooth function of a Gaussian to second order, from divided differences.
//
// For x ~ N(0, diag(sigma^2)) and z = x / sigma, the expansion y = f(0) + sum_i d_i z_i + 1/2 sum_ij a_ij z_i z_j
// has (Isserlis' theorem: E[z_i z_j z_k z_l] = d_ij d_kl + d_ik d_jl + d_il d_jk)
//   E[y]          = f(0) + 1/2 sum_i a_ii,
//   Cov(y)        = sum_i d_i d_i^T + 1/2 sum_ij a_ij a_ij^T,
//   Cov(y, x_i)   = d_i sigma_i           (the quadratic part is uncorrelated with x: odd moments),
// the moments of the Gaussian second-order filter (Gelb, Applied Optimal Estimation, 1974, 6.1). The coefficients
// come from central differences of step sigma_i, so the result is exact for a quadratic f. Unlike the unscented
// transform's 2n + 1 points, which see only the a_ii, the mixed a_ij are kept: a product of two uncertain angles is
// exactly the kind of term this is used for (the error-state EKF's alignment).
#include <Eigen/Core>

namespace helitrack {

template <int M>
struct SecondOrderMoments {
  Eigen::Matrix<double, M, 1> mean;
  Eigen::Matrix<double, M, M> covariance;
};

/// f: Eigen::Matrix<double, N, 1> -> Eigen::Matrix<double, M, 1>. Inputs with sigma_i = 0 are skipped. `cross`
/// (optional) receives Cov(y, x). Evaluates f 1 + 2 n + 4 n (n - 1) / 2 times (n the inputs with sigma_i > 0); no
/// allocation.
template <int N, int M, class F>
SecondOrderMoments<M> SecondOrderMomentsOf(const F& f, const Eigen::Matrix<double, N, 1>& sigma,
                                           Eigen::Matrix<double, M, N>* cross = nullptr) {
  using VecN = Eigen::Matrix<double, N, 1>;
  using VecM = Eigen::Matrix<double, M, 1>;
  const VecM f0 = f(VecN::Zero());
  Eigen::Matrix<double, M, N> d = Eigen::Matrix<double, M, N>::Zero();
  SecondOrderMoments<M> out;
  out.mean = f0;
  out.covariance.setZero();
  for (int i = 0; i < N; ++i) {
    if (!(sigma[i] > 0.0)) continue;
    VecN x = VecN::Zero();
    x[i] = sigma[i];
    const VecM plus = f(x);
    x[i] = -sigma[i];
    const VecM minus = f(x);
    d.col(i) = 0.5 * (plus - minus);
    const VecM a_ii = plus + minus - 2.0 * f0;
    out.mean += 0.5 * a_ii;
    out.covariance.noalias() += d.col(i) * d.col(i).transpose() + 0.5 * a_ii * a_ii.transpose();
    for (int j = 0; j < i; ++j) {
      if (!(sigma[j] > 0.0)) continue;
      VecN y = VecN::Zero();
      y[i] = sigma[i];
      y[j] = sigma[j];
      const VecM pp = f(y);
      y[j] = -sigma[j];
      const VecM pm = f(y);
      y[i] = -sigma[i];
      const VecM mm = f(y);
      y[j] = sigma[j];
      const VecM mp = f(y);
      const VecM a_ij = 0.25 * (pp - pm - mp + mm);
      out.covariance.noalias() += a_ij * a_ij.transpose();  // the (i, j) and (j, i) terms of 1/2 sum_ij
    }
  }
  if (cross != nullptr) *cross = d * sigma.asDiagonal();
  return out;
}

}  // namespace helitrack
