#include "helitrack/math/box_qp.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

namespace helitrack {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// A new pivot d^2 = H_jj - l'l of the bordered factor must exceed this fraction of H_jj, else H_FF is treated as
// numerically singular (a relative pivot of 64 eps is far below 1/cond for any H this solver is meant for).
constexpr double kPivotRelTol = 64.0 * std::numeric_limits<double>::epsilon();

// [lo, hi] is a non-empty set of reals.
bool IsValidInterval(double lo, double hi) {
  return !std::isnan(lo) && !std::isnan(hi) && lo <= hi && lo < kInf && hi > -kInf;
}

void SetSafePoint(const Eigen::Ref<const Eigen::VectorXd>& lo, const Eigen::Ref<const Eigen::VectorXd>& hi,
                  Eigen::Ref<Eigen::VectorXd> x) {
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    double v = std::isfinite(x(i)) ? x(i) : 0.0;
    if (IsValidInterval(lo(i), hi(i))) v = std::clamp(v, lo(i), hi(i));
    x(i) = v;
  }
}

}  // namespace

const char* ToString(BoxQpStatus s) {
  switch (s) {
    case BoxQpStatus::kOptimal: return "optimal";
    case BoxQpStatus::kIterationLimit: return "iteration_limit";
    case BoxQpStatus::kInfeasible: return "infeasible";
    case BoxQpStatus::kInvalidInput: return "invalid_input";
  }
  return "unknown";
}

BoxQpSolver::BoxQpSolver(int max_size, BoxQpSettings settings)
    : max_size_(std::max(max_size, 0)),
      settings_(settings),
      factor_(Eigen::MatrixXd::Zero(max_size_, max_size_)),
      gradient_(Eigen::VectorXd::Zero(max_size_)),
      step_(Eigen::VectorXd::Zero(max_size_)),
      work_(Eigen::VectorXd::Zero(max_size_)),
      free_index_(static_cast<std::size_t>(max_size_), -1),
      free_position_(static_cast<std::size_t>(max_size_), -1),
      bound_(static_cast<std::size_t>(max_size_), Bound::kFree) {}

void BoxQpSolver::ComputeGradient(const Eigen::Ref<const Eigen::MatrixXd>& h,
                                  const Eigen::Ref<const Eigen::VectorXd>& g,
                                  const Eigen::Ref<const Eigen::VectorXd>& x, int n) {
  // grad = H x + g from the lower triangle only: column j contributes H_jj x_j and the strictly lower part
  // H_(j+1:n, j) to both grad_(j+1:n) (times x_j) and grad_j (dotted with x_(j+1:n)).
  auto grad = gradient_.head(n);
  grad = g;
  for (int j = 0; j < n; ++j) {
    const int below = n - j - 1;
    double sum = h(j, j) * x(j);
    if (below > 0) {
      const auto column = h.col(j).tail(below);
      sum += column.dot(x.tail(below));
      grad.tail(below) += x(j) * column;
    }
    grad(j) += sum;
  }
}

// Borders L (free_count_ x free_count_) with coordinate `index`: [L 0; l' d] with L l = H_F,index and
// d^2 = H_index,index - l'l. Returns false if the pivot is not safely positive.
bool BoxQpSolver::AppendFree(const Eigen::Ref<const Eigen::MatrixXd>& h, int index) {
  const int m = free_count_;
  auto l = work_.head(m);
  for (int k = 0; k < m; ++k) l(k) = HessianEntry(h, free_index_[k], index);
  if (m > 0) factor_.topLeftCorner(m, m).triangularView<Eigen::Lower>().solveInPlace(l);
  const double diagonal = h(index, index);
  const double pivot_squared = diagonal - l.squaredNorm();
  if (!(pivot_squared > kPivotRelTol * std::abs(diagonal))) return false;
  factor_.row(m).head(m) = l.transpose();
  factor_(m, m) = std::sqrt(pivot_squared);
  free_index_[m] = index;
  free_position_[index] = m;
  free_count_ = m + 1;
  return true;
}

// Deletes row and column `position` of L. With L = [L11 0 0; l21' d 0; L31 l32 L33], the factor of H_FF without
// that coordinate is [L11 0; L31 L33~] where L33~ L33~' = L33 L33' + l32 l32' (a rank-one update, always stable).
void BoxQpSolver::RemoveFree(int position) {
  const int m = free_count_;
  const int p = position;
  const int r = m - 1 - p;
  auto w = work_.head(r);
  for (int i = 0; i < r; ++i) w(i) = factor_(p + 1 + i, p);
  for (int c = 0; c < p; ++c)
    for (int i = p + 1; i < m; ++i) factor_(i - 1, c) = factor_(i, c);
  for (int c = p + 1; c < m; ++c)
    for (int i = c; i < m; ++i) factor_(i - 1, c - 1) = factor_(i, c);
  // Rank-one update of the r x r trailing block at (p, p) by w w' (Givens form, column by column).
  for (int k = 0; k < r; ++k) {
    const int kk = p + k;
    const double lkk = factor_(kk, kk);
    const double radius = std::hypot(lkk, w(k));
    const double c = radius / lkk;
    const double s = w(k) / lkk;
    factor_(kk, kk) = radius;
    const int below = r - k - 1;
    if (below > 0) {
      auto column = factor_.col(kk).segment(kk + 1, below);
      auto rest = w.tail(below);
      column = (column + s * rest) / c;
      rest = c * rest - s * column;
    }
  }
  for (int k = p; k < m - 1; ++k) {
    free_index_[k] = free_index_[k + 1];
    free_position_[free_index_[k]] = k;
  }
  free_count_ = m - 1;
}

// Rebuilds L from scratch for the current free set (at the start of a solve, and if an updated factor ever loses a
// safe pivot): gathers H_FF into the factor's storage and runs Eigen's blocked in-place LLT on it.
bool BoxQpSolver::Refactor(const Eigen::Ref<const Eigen::MatrixXd>& h, int n) {
  int m = 0;
  for (int i = 0; i < n; ++i) {
    free_position_[i] = -1;
    if (bound_[i] == Bound::kFree) {
      free_index_[m] = i;
      free_position_[i] = m;
      ++m;
    }
  }
  free_count_ = m;
  if (m == 0) return true;
  for (int b = 0; b < m; ++b)
    for (int a = b; a < m; ++a) factor_(a, b) = HessianEntry(h, free_index_[a], free_index_[b]);
  Eigen::Ref<Eigen::MatrixXd> block(factor_.topLeftCorner(m, m));
  const Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>, Eigen::Lower> llt(block);
  if (llt.info() != Eigen::Success) return false;
  for (int k = 0; k < m; ++k) {
    const double pivot = factor_(k, k);
    if (!(pivot * pivot > kPivotRelTol * std::abs(h(free_index_[k], free_index_[k])))) return false;
  }
  return true;
}

void BoxQpSolver::FillInfo(const Eigen::Ref<const Eigen::VectorXd>& g, const Eigen::Ref<const Eigen::VectorXd>& lo,
                           const Eigen::Ref<const Eigen::VectorXd>& hi, const Eigen::Ref<const Eigen::VectorXd>& x,
                           int n, BoxQpInfo* info) const {
  if (info == nullptr) return;
  const auto grad = gradient_.head(n);
  info->objective = 0.5 * x.dot(grad + g);  // x'Hx = x'(grad - g)
  double projected = 0.0;
  double complementarity = 0.0;
  double natural = 0.0;
  int active = 0;
  for (int i = 0; i < n; ++i) {
    const double gi = grad(i);
    double pg = gi;
    if (lo(i) == hi(i)) {
      pg = 0.0;
    } else if (x(i) <= lo(i)) {
      pg = std::min(gi, 0.0);
    } else if (x(i) >= hi(i)) {
      pg = std::max(gi, 0.0);
    }
    if (bound_[i] != Bound::kFree) ++active;
    projected = std::max(projected, std::abs(pg));
    double comp = 0.0;
    if (std::isfinite(lo(i))) comp += std::max(gi, 0.0) * (x(i) - lo(i));
    if (std::isfinite(hi(i))) comp += std::max(-gi, 0.0) * (hi(i) - x(i));
    complementarity = std::max(complementarity, comp);
    natural = std::max(natural, std::abs(x(i) - std::clamp(x(i) - gi, lo(i), hi(i))));
  }
  info->active_set_size = active;
  info->projected_gradient_inf = projected;
  info->complementarity_inf = complementarity;
  info->kkt_residual = natural;
}

BoxQpStatus BoxQpSolver::Solve(const Eigen::Ref<const Eigen::MatrixXd>& hessian,
                               const Eigen::Ref<const Eigen::VectorXd>& g, const Eigen::Ref<const Eigen::VectorXd>& lo,
                               const Eigen::Ref<const Eigen::VectorXd>& hi, Eigen::Ref<Eigen::VectorXd> x,
                               BoxQpInfo* info) noexcept {
  const auto finish = [&](BoxQpStatus status, int iterations, int releases) {
    if (info != nullptr) {
      *info = BoxQpInfo{};
      info->status = status;
      info->iterations = iterations;
      info->bound_releases = releases;
    }
    return status;
  };
  const auto fail = [&](BoxQpStatus status, int iterations) {
    SetSafePoint(lo, hi, x);
    return finish(status, iterations, 0);
  };

  const Eigen::Index size = g.size();
  if (size > max_size_ || hessian.rows() != size || hessian.cols() != size || lo.size() != size ||
      hi.size() != size || x.size() != size) {
    return finish(BoxQpStatus::kInvalidInput, 0, 0);
  }
  const int n = static_cast<int>(size);

  // Validation: finite H (lower triangle), g and start; no NaN bound; then a non-empty interval per coordinate.
  double hessian_max = 0.0;
  for (int j = 0; j < n; ++j) {
    for (int i = j; i < n; ++i) {
      const double hij = hessian(i, j);
      if (!std::isfinite(hij)) return fail(BoxQpStatus::kInvalidInput, 0);
      hessian_max = std::max(hessian_max, std::abs(hij));
    }
  }
  if (!g.allFinite() || !x.allFinite()) return fail(BoxQpStatus::kInvalidInput, 0);
  for (int i = 0; i < n; ++i) {
    if (std::isnan(lo(i)) || std::isnan(hi(i))) return fail(BoxQpStatus::kInvalidInput, 0);
  }
  for (int i = 0; i < n; ++i) {
    if (!IsValidInterval(lo(i), hi(i))) return fail(BoxQpStatus::kInfeasible, 0);
  }
  const double g_inf = g.lpNorm<Eigen::Infinity>();

  // Feasible start: projection of the guess; coordinates on a bound start in the working set.
  for (int i = 0; i < n; ++i) {
    x(i) = std::clamp(x(i), lo(i), hi(i));
    if (lo(i) == hi(i)) {
      bound_[i] = Bound::kFixed;
    } else if (x(i) == lo(i)) {
      bound_[i] = Bound::kLower;
    } else if (x(i) == hi(i)) {
      bound_[i] = Bound::kUpper;
    } else {
      bound_[i] = Bound::kFree;
    }
  }
  if (!Refactor(hessian, n)) return fail(BoxQpStatus::kInvalidInput, 0);
  ComputeGradient(hessian, g, x, n);

  int iterations = 0;
  int releases = 0;
  BoxQpStatus status = BoxQpStatus::kIterationLimit;
  while (iterations < settings_.max_iterations) {
    ++iterations;
    // Newton step on the free block: H_FF p_F = -grad_F (p_W = 0), so x + p minimises q with W held.
    const int m = free_count_;
    auto p = step_.head(m);
    for (int k = 0; k < m; ++k) p(k) = -gradient_(free_index_[k]);
    if (m > 0) {
      const auto l = factor_.topLeftCorner(m, m);
      l.triangularView<Eigen::Lower>().solveInPlace(p);
      l.transpose().triangularView<Eigen::Upper>().solveInPlace(p);
    }
    // Ratio test: the longest step alpha <= 1 along p that stays in the box, and the bound that blocks it.
    double alpha = 1.0;
    int blocking = -1;
    for (int k = 0; k < m; ++k) {
      const int i = free_index_[k];
      double t = kInf;
      if (p(k) < 0.0) {
        t = (lo(i) - x(i)) / p(k);
      } else if (p(k) > 0.0) {
        t = (hi(i) - x(i)) / p(k);
      }
      if (t < alpha) {
        alpha = t;
        blocking = k;
      }
    }
    for (int k = 0; k < m; ++k) {
      const int i = free_index_[k];
      x(i) = std::clamp(x(i) + alpha * p(k), lo(i), hi(i));
    }
    if (blocking >= 0) {
      // A bound blocks: x moves to it (exactly) and the coordinate joins the working set.
      const int i = free_index_[blocking];
      const bool at_lower = p(blocking) < 0.0;
      x(i) = at_lower ? lo(i) : hi(i);
      bound_[i] = at_lower ? Bound::kLower : Bound::kUpper;
      free_position_[i] = -1;
      RemoveFree(blocking);
      ComputeGradient(hessian, g, x, n);
      continue;
    }
    // x minimises q on the current face. Multipliers: lambda_i = grad_i at lo_i, -grad_i at hi_i.
    ComputeGradient(hessian, g, x, n);
    const double tolerance =
        settings_.multiplier_tolerance * (g_inf + hessian_max * x.lpNorm<Eigen::Infinity>());
    double most_negative = -tolerance;
    int release = -1;
    for (int i = 0; i < n; ++i) {
      double lambda = kInf;
      if (bound_[i] == Bound::kLower) {
        lambda = gradient_(i);
      } else if (bound_[i] == Bound::kUpper) {
        lambda = -gradient_(i);
      }
      if (lambda < most_negative) {
        most_negative = lambda;
        release = i;
      }
    }
    if (release < 0) {
      status = BoxQpStatus::kOptimal;
      break;
    }
    bound_[release] = Bound::kFree;
    ++releases;
    if (!AppendFree(hessian, release) && !Refactor(hessian, n)) return fail(BoxQpStatus::kInvalidInput, iterations);
  }
  finish(status, iterations, releases);
  FillInfo(g, lo, hi, x, n, info);
  return status;
}

}  // namespace helitrack
