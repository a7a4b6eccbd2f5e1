// Out-of-line test helpers (see test_util.hpp).
#include "test_util.hpp"

#include <Eigen/Eigenvalues>

namespace helitrack::test {

double SpectralRadius(const Eigen::MatrixXd& m) { return m.eigenvalues().cwiseAbs().maxCoeff(); }

}  // namespace helitrack::test
