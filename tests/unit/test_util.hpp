#pragma once
// Shared helpers of the unit tests.
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "helitrack/math/types.hpp"

// HELITRACK_TEST_SANITIZED: defined in an AddressSanitizer build (GCC's macro, Clang's feature test), where the
// plant integration runs many times slower and long sweeps test fewer cases.
#if defined(__SANITIZE_ADDRESS__)
#define HELITRACK_TEST_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define HELITRACK_TEST_SANITIZED 1
#endif
#endif

namespace helitrack::test {

/// Central-difference step and tolerance scale: truncation O(h^2) balances rounding O(eps/h) at h ~ eps^(1/3).
inline double FiniteDifferenceStep(double scale = 1.0) {
  return std::cbrt(std::numeric_limits<double>::epsilon()) * std::max(1.0, std::abs(scale));
}

/// Uniform random vector in [lo, hi]^3 from a seeded generator.
/// A vector of random draws in a fixed order: `draw(i)` gives component i, the last component drawn first. Never
/// `Vec3(u(rng), u(rng), u(rng))`: a call's arguments are evaluated in an unspecified order (GCC right to left,
/// Clang left to right), which would give each compiler other test data. Last first is the order GCC used when the
/// tests were written, so their data are unchanged.
template <class Vector, class Draw>
Vector DrawLastFirst(Draw&& draw) {
  Vector v;
  for (int i = static_cast<int>(v.size()) - 1; i >= 0; --i) v[i] = draw(i);
  return v;
}

inline Vec3 RandomVec3(std::mt19937_64& rng, double lo, double hi) {
  std::uniform_real_distribution<double> u(lo, hi);
  return DrawLastFirst<Vec3>([&](int) { return u(rng); });
}

/// Result of running a shell command: exit code and combined output.
struct CommandResult {
  int exit_code = -1;
  std::string output;
};

inline CommandResult RunCommand(const std::string& command) {
  CommandResult result;
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (!pipe) return result;
  std::array<char, 4096> buffer{};
  while (std::fgets(buffer.data(), buffer.size(), pipe)) result.output += buffer.data();
  const int status = pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

/// A fresh scratch directory under the system temp dir, removed at scope exit.
class ScratchDir {
 public:
  explicit ScratchDir(const std::string& name) {
    path_ = std::filesystem::temp_directory_path() /
            ("helitrack_test_" + name + "_" + std::to_string(std::random_device{}()));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~ScratchDir() { std::filesystem::remove_all(path_); }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;

  const std::filesystem::path& path() const { return path_; }
  std::string Write(const std::string& file, const std::string& text) const {
    const auto p = path_ / file;
    std::filesystem::create_directories(p.parent_path());
    std::ofstream(p) << text;
    return p.string();
  }

 private:
  std::filesystem::path path_;
};

/// The source tree and the helitrack program under test. Their paths are compiled into test_util.cpp only, so every
/// other test object is the same whichever folder the tree is in (ccache shares them between checkouts, and the
/// mutation tool's copy of the tree rebuilds only what a mutant changes).
const char* SourceDir();
const char* CliPath();
std::string SourcePath(const std::string& relative);
/// The names without extension of the .yaml files directly in `relative_dir` of the source tree, sorted (every
/// shipped controller: "config/controllers").
std::vector<std::string> YamlStemsIn(const std::string& relative_dir);

/// The program under test and the shipped files the tests fly, as paths (inline: each is built once, before any
/// test file's own constants that use it).
inline const std::string kCli = CliPath();
inline const std::string kPaperScenario = SourcePath("config/paper_helix.yaml");
inline const std::string kFullWindScenario = SourcePath("config/xcell_full_wind.yaml");
inline const std::string kRtkScenario = SourcePath("config/paper_helix_rtk.yaml");
inline const std::string kPaperController = SourcePath("config/controllers/mpc_backstepping_paper.yaml");
inline const std::string kTunedController = SourcePath("config/controllers/mpc_backstepping_tuned.yaml");
inline const std::string kRobustController = SourcePath("config/controllers/mpc_backstepping_robust.yaml");
inline const std::string kPidController = SourcePath("config/controllers/cascaded_pid.yaml");

/// The bytes of a file ("" when it cannot be read).
inline std::string ReadFile(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return text;
}

/// A rows x cols matrix of independent uniform entries in [lo, hi].
Eigen::MatrixXd RandomMatrix(std::mt19937_64& rng, int rows, int cols, double lo, double hi);

/// The DARE's solution P = Q + A'PA - A'PB (R + B'PB)^-1 B'PA by value iteration, one step at a time from P = Q
/// (the cost-to-go of a horizon of k steps for k -> infinity; converges like rho(A - BK)^(2k)), until a step changes
/// P by less than rounding or after 100,000 steps: the test oracle for the library's Riccati solver and LQR gains.
Eigen::MatrixXd DareByValueIteration(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, const Eigen::MatrixXd& q,
                                     const Eigen::MatrixXd& r);

/// max |eigenvalue| of a square matrix (Eigen's general eigen-solver, compiled once in test_util.cpp: it is one of
/// the heaviest templates to instantiate).
double SpectralRadius(const Eigen::MatrixXd& m);

}  // namespace helitrack::test

// The program under test, for the tests that run it (`std::string(HELITRACK_CLI) + " run ..."`).
#ifndef HELITRACK_CLI
#define HELITRACK_CLI (::helitrack::test::CliPath())
#endif
