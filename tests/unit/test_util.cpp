// Out-of-line test helpers (see test_util.hpp).
#include "test_util.hpp"

#include <algorithm>
#include <filesystem>
#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

namespace helitrack::test {

const char* SourceDir() { return HELITRACK_SOURCE_DIR_PATH; }
const char* CliPath() { return HELITRACK_CLI_PATH; }
std::string SourcePath(const std::string& relative) { return std::string(SourceDir()) + "/" + relative; }

std::vector<std::string> YamlStemsIn(const std::string& relative_dir) {
  std::vector<std::string> names;
  for (const auto& entry : std::filesystem::directory_iterator(SourcePath(relative_dir))) {
    if (entry.is_regular_file() && entry.path().extension() == ".yaml") names.push_back(entry.path().stem().string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

Eigen::MatrixXd RandomMatrix(std::mt19937_64& rng, int rows, int cols, double lo, double hi) {
  std::uniform_real_distribution<double> u(lo, hi);
  Eigen::MatrixXd m(rows, cols);
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j) m(i, j) = u(rng);
  return m;
}

Eigen::MatrixXd DareByValueIteration(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, const Eigen::MatrixXd& q,
                                     const Eigen::MatrixXd& r) {
  Eigen::MatrixXd p = q;
  for (int step = 0; step < 100000; ++step) {
    const Eigen::MatrixXd s = r + b.transpose() * p * b;
    const Eigen::MatrixXd next =
        q + a.transpose() * p * a - a.transpose() * p * b * s.ldlt().solve(b.transpose() * p * a);
    const double change = (next - p).cwiseAbs().maxCoeff();
    // Kept symmetric: rounding leaves an antisymmetric part that A'PA amplifies when A is unstable.
    p = 0.5 * (next + next.transpose());
    if (change <= 1e-15 * p.cwiseAbs().maxCoeff()) break;
  }
  return p;
}

double SpectralRadius(const Eigen::MatrixXd& m) { return m.eigenvalues().cwiseAbs().maxCoeff(); }

}  // namespace helitrack::test
