// `helitrack trim`: the hover equilibrium of the plant (Section II) at zero velocity.
#include <fmt/core.h>

#include <nlohmann/json.hpp>
#include <string>

#include "commands.hpp"
#include "helitrack/io/scenario_io.hpp"
#include "helitrack/io/vehicle_io.hpp"
#include "helitrack/model/trim.hpp"

namespace helitrack::app {

int RunTrim(const TrimCliOptions& o) {
  const HelicopterParameters params = o.vehicle_file.empty() ? HelicopterParameters{}
                                                              : io::LoadVehicleFile(o.vehicle_file);
  ForceModel model = ForceModel::kPaper;  // the CLI checked the name against the same table
  for (const auto& [name, value] : io::ForceModelNames())
    if (name == o.fidelity) model = value;
  const HoverTrim trim = SolveHoverTrim(params, model);
  if (!trim.converged) {
    fmt::print(stderr, "helitrack: error: hover trim did not converge (residual {:.3e})\n", trim.residual_norm);
    return kExitRunFailed;
  }
  if (o.json) {
    const nlohmann::json out = {{"T_M", trim.inputs.thrust_main_n}, {"T_T", trim.inputs.thrust_tail_n},
                                {"a", trim.inputs.tilt_lon_rad},    {"b", trim.inputs.tilt_lat_rad},
                                {"phi", trim.roll_rad},             {"theta", trim.pitch_rad}};
    fmt::print("{}\n", out.dump());
    return kExitOk;
  }
  fmt::print("hover trim, {} force model ({}), {} Newton iterations, residual {:.1e}\n", o.fidelity,
             model == ForceModel::kFull ? "eq 9" : "eq 10", trim.iterations, trim.residual_norm);
  fmt::print("  T_M   = {:12.6f} N      main-rotor thrust\n", trim.inputs.thrust_main_n);
  fmt::print("  T_T   = {:12.6f} N      tail-rotor thrust\n", trim.inputs.thrust_tail_n);
  fmt::print("  a     = {:12.6e} rad    longitudinal tilt\n", trim.inputs.tilt_lon_rad);
  fmt::print("  b     = {:12.6e} rad    lateral tilt\n", trim.inputs.tilt_lat_rad);
  fmt::print("  phi   = {:12.6e} rad    roll\n", trim.roll_rad);
  fmt::print("  theta = {:12.6e} rad    pitch\n", trim.pitch_rad);
  return kExitOk;
}

}  // namespace helitrack::app
