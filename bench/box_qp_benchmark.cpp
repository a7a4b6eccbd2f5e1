// Box QP solver (issue #7) on MPC-shaped problems: condensed MPC of two double integrators with |u| <= 1 along a
// closed-loop run (reference steps make bounds switch on and off), n = 2 x horizon. Compared with dlib's
// solve_qp_box_constrained on the identical QPs. Setup (problem sequence, solver objects) is outside the loops.
#include <benchmark/benchmark.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <dlib/optimization.h>
#include <vector>

#include "helitrack/math/box_qp.hpp"

namespace {

struct MpcSequence {
  Eigen::MatrixXd h;
  std::vector<Eigen::VectorXd> g;
  Eigen::VectorXd lo, hi;
};

// Same construction as tests/unit/box_qp_test.cpp (MakeMpcSequence): H = Gamma' Qbar Gamma + r I,
// g = Gamma' Qbar (Phi s - ref), s driven by the applied first move.
MpcSequence MakeMpcSequence(int horizon, int steps) {
  constexpr int kStates = 4, kInputs = 2;
  constexpr double kDt = 0.1, kInputLimit = 1.0, kInputWeight = 0.05;
  Eigen::Matrix4d a = Eigen::Matrix4d::Identity();
  a(0, 1) = a(2, 3) = kDt;
  Eigen::Matrix<double, 4, 2> b = Eigen::Matrix<double, 4, 2>::Zero();
  b(0, 0) = b(2, 1) = 0.5 * kDt * kDt;
  b(1, 0) = b(3, 1) = kDt;
  const int nu = kInputs * horizon, nx = kStates * horizon;
  Eigen::MatrixXd phi(nx, kStates), gamma = Eigen::MatrixXd::Zero(nx, nu);
  Eigen::Matrix4d power = Eigen::Matrix4d::Identity();
  for (int k = 0; k < horizon; ++k) {
    power = a * power;
    phi.block(kStates * k, 0, kStates, kStates) = power;
    Eigen::Matrix4d ai = Eigen::Matrix4d::Identity();
    for (int j = k; j >= 0; --j) {
      gamma.block(kStates * k, kInputs * j, kStates, kInputs) = ai * b;
      ai = a * ai;
    }
  }
  Eigen::VectorXd qbar(nx);
  for (int k = 0; k < horizon; ++k) qbar.segment(kStates * k, kStates) << 10.0, 1.0, 10.0, 1.0;
  MpcSequence seq;
  seq.h = gamma.transpose() * qbar.asDiagonal() * gamma + kInputWeight * Eigen::MatrixXd::Identity(nu, nu);
  seq.lo = Eigen::VectorXd::Constant(nu, -kInputLimit);
  seq.hi = Eigen::VectorXd::Constant(nu, kInputLimit);
  helitrack::BoxQpSolver solver(nu);
  Eigen::Vector4d s = Eigen::Vector4d::Zero();
  for (int step = 0; step < steps; ++step) {
    Eigen::VectorXd ref(nx);
    for (int k = 0; k < horizon; ++k) {
      const double t = (step + k + 1) * kDt;
      const double x_ref = (static_cast<int>(t / 5.0) % 2 == 1) ? 4.0 : 0.0;
      ref.segment(kStates * k, kStates) << x_ref, 0.0, std::sin(0.4 * t), 0.4 * std::cos(0.4 * t);
    }
    seq.g.push_back(gamma.transpose() * qbar.asDiagonal() * (phi * s - ref));
    Eigen::VectorXd u = Eigen::VectorXd::Zero(nu);
    solver.Solve(seq.h, seq.g.back(), seq.lo, seq.hi, u);
    s = a * s + b * u.head(kInputs);
  }
  return seq;
}

constexpr int kSteps = 200;

void ShiftOneSample(Eigen::VectorXd& u) {
  const Eigen::Index n = u.size();
  for (Eigen::Index i = 0; i + 2 < n; ++i) u(i) = u(i + 2);  // last move repeated
}

void BM_BoxQpWarm(benchmark::State& state) {
  const MpcSequence seq = MakeMpcSequence(static_cast<int>(state.range(0)), kSteps);
  const int nu = static_cast<int>(seq.h.rows());
  helitrack::BoxQpSolver solver(nu);
  Eigen::VectorXd u = Eigen::VectorXd::Zero(nu);
  helitrack::BoxQpInfo info;
  int step = 0;
  double iterations = 0.0;
  for (auto _ : state) {
    ShiftOneSample(u);
    solver.Solve(seq.h, seq.g[step], seq.lo, seq.hi, u, &info);
    benchmark::DoNotOptimize(u.data());
    iterations += info.iterations;
    step = (step + 1) % kSteps;
  }
  state.counters["n"] = nu;
  state.counters["iterations"] = benchmark::Counter(iterations, benchmark::Counter::kAvgIterations);
}

void BM_BoxQpCold(benchmark::State& state) {
  const MpcSequence seq = MakeMpcSequence(static_cast<int>(state.range(0)), kSteps);
  const int nu = static_cast<int>(seq.h.rows());
  helitrack::BoxQpSolver solver(nu);
  Eigen::VectorXd u = Eigen::VectorXd::Zero(nu);
  helitrack::BoxQpInfo info;
  int step = 0;
  double iterations = 0.0;
  for (auto _ : state) {
    u.setZero();
    solver.Solve(seq.h, seq.g[step], seq.lo, seq.hi, u, &info);
    benchmark::DoNotOptimize(u.data());
    iterations += info.iterations;
    step = (step + 1) % kSteps;
  }
  state.counters["n"] = nu;
  state.counters["iterations"] = benchmark::Counter(iterations, benchmark::Counter::kAvgIterations);
}

// dlib's box QP with its default accuracy (eps = 1e-10, max_iter = 30000), warm-started the same way.
void BM_DlibSolveQpBoxConstrainedWarm(benchmark::State& state) {
  const MpcSequence seq = MakeMpcSequence(static_cast<int>(state.range(0)), kSteps);
  const long nu = seq.h.rows();
  dlib::matrix<double> q(nu, nu);
  dlib::matrix<double, 0, 1> lower(nu), upper(nu), alpha(nu), b(nu);
  for (long i = 0; i < nu; ++i) {
    lower(i) = seq.lo(i);
    upper(i) = seq.hi(i);
    alpha(i) = 0.0;
    for (long j = 0; j < nu; ++j) q(i, j) = seq.h(i, j);
  }
  std::vector<dlib::matrix<double, 0, 1>> gs(kSteps, dlib::matrix<double, 0, 1>(nu));
  for (int k = 0; k < kSteps; ++k)
    for (long i = 0; i < nu; ++i) gs[k](i) = seq.g[k](i);
  int step = 0;
  double iterations = 0.0;
  for (auto _ : state) {
    for (long i = 0; i + 2 < nu; ++i) alpha(i) = alpha(i + 2);
    iterations += static_cast<double>(dlib::solve_qp_box_constrained(q, gs[step], alpha, lower, upper));
    benchmark::DoNotOptimize(&alpha(0));
    step = (step + 1) % kSteps;
  }
  state.counters["n"] = static_cast<double>(nu);
  state.counters["iterations"] = benchmark::Counter(iterations, benchmark::Counter::kAvgIterations);
}

}  // namespace

// Horizon 6 (n = 12, the paper's N_F = 6 for the horizontal subsystem) and 20 (n = 40, the solver's design size).
BENCHMARK(BM_BoxQpWarm)->Arg(6)->Arg(20);
BENCHMARK(BM_BoxQpCold)->Arg(6)->Arg(20);
BENCHMARK(BM_DlibSolveQpBoxConstrainedWarm)->Arg(6)->Arg(20);
