// Links helitrack::helitrack from the installed package and checks one fact of physics: at the hover trim the
// plant is at rest (every acceleration vanishes).
#include <cstdio>
#include <helitrack/model/helicopter.hpp>
#include <helitrack/model/trim.hpp>

int main() {
  const helitrack::HelicopterParameters params;
  const helitrack::HoverTrim trim = helitrack::SolveHoverTrim(params, helitrack::ForceModel::kPaper);
  helitrack::PlantState state;
  state.euler_rad = helitrack::Vec3(trim.roll_rad, trim.pitch_rad, 0.0);
  const helitrack::PlantState rate =
      helitrack::PlantDerivative(params, {}, state, trim.inputs, helitrack::Disturbance{});
  const double residual = rate.velocity_ned_mps.norm() + rate.omega_body_radps.norm();
  std::printf("consumer: hover trim T_M = %.4f N, residual acceleration %.2e\n", trim.inputs.thrust_main_n, residual);
  return trim.converged && residual < 1e-9 ? 0 : 1;
}
