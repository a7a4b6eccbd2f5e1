// The vehicle and the plant of Section II: parameters, states, rotor inputs, disturbances, the state derivative of
// eqs (1)-(13), the rotor force and torque functions and the hover trim.
#include <string>

#include "common.hpp"
#include "helitrack/math/rk4.hpp"
#include "helitrack/model/helicopter.hpp"
#include "helitrack/model/parameters.hpp"
#include "helitrack/model/trim.hpp"

namespace helitrack::python {
namespace {

// The flat layout of a PlantState: the 12 rigid-body states of eqs (1)-(4), then the actuator states.
constexpr int kRigidStates = 12;
constexpr int kAllStates = 22;

py::array_t<double> StateToArray(const PlantState& x, int size) {
  py::array_t<double> out(size);
  auto a = out.mutable_unchecked<1>();
  const auto put = [&](int at, const auto& v) {
    for (int i = 0; i < v.size(); ++i) a(at + i) = v[i];
  };
  put(0, x.position_ned_m);
  put(3, x.velocity_ned_mps);
  put(6, x.euler_rad);
  put(9, x.omega_body_radps);
  if (size == kAllStates) {
    put(12, x.flap_rad);
    put(14, x.servo_position);
    put(18, x.servo_rate);
  }
  return out;
}

PlantState StateFromArray(py::handle obj, const std::string& name) {
  const py::array array = RealArray(obj, name);
  if (array.ndim() != 1 || (array.shape(0) != kRigidStates && array.shape(0) != kAllStates)) {
    throw py::value_error(name + ": expected shape (12,) (P, V, eta, omega) or (22,) (with flap, servo position, "
                          "servo rate), got " + ShapeText(array));
  }
  const auto v = py::array_t<double, py::array::forcecast>::ensure(array);
  const auto get = [&](int at, auto* out) {
    for (int i = 0; i < out->size(); ++i) (*out)[i] = v.at(at + i);
  };
  PlantState x;
  get(0, &x.position_ned_m);
  get(3, &x.velocity_ned_mps);
  get(6, &x.euler_rad);
  get(9, &x.omega_body_radps);
  if (array.shape(0) == kAllStates) {
    get(12, &x.flap_rad);
    get(14, &x.servo_position);
    get(18, &x.servo_rate);
  }
  return x;
}

// A PlantState or an array of shape (12,) / (22,); `size` receives the array length (0 for a PlantState).
PlantState AsState(py::handle obj, const std::string& name, int* size) {
  if (py::isinstance<PlantState>(obj)) {
    *size = 0;
    return obj.cast<PlantState>();
  }
  PlantState x = StateFromArray(obj, name);
  *size = static_cast<int>(py::array::ensure(obj).shape(0));
  return x;
}

Vec4 InputsToVec(const RotorInputs& u) {
  return Vec4(u.thrust_main_n, u.thrust_tail_n, u.tilt_lon_rad, u.tilt_lat_rad);
}

}  // namespace

RotorInputs AsRotorInputs(py::handle obj, const std::string& name) {
  if (py::isinstance<RotorInputs>(obj)) return obj.cast<RotorInputs>();
  const Vec4 v = ToVec<4>(obj, name + " (T_M, T_T, a, b)");
  return RotorInputs{v[0], v[1], v[2], v[3]};
}

namespace {

// The vehicle parameters and the plant options.
void BindVehicleAndPlantOptions(py::module_& m) {
  py::class_<HelicopterParameters> params(m, "HelicopterParameters",
                                          "Vehicle parameters of Section II. Defaults: the paper's Section V values "
                                          "(Gavrilets' X-Cell 60); the actuator limits are beyond the paper.");
  params.def(py::init<>())
      .def_readwrite("mass_kg", &HelicopterParameters::mass_kg, "m [kg]")
      .def_readwrite("gravity_mps2", &HelicopterParameters::gravity_mps2, "g [m/s^2]")
      .def_readwrite("hub_stiffness_nm_per_rad", &HelicopterParameters::hub_stiffness_nm_per_rad,
                     "c_m of eq (12) [N m/rad]")
      .def_readwrite("rotor_torque_coeff_m_per_sqrt_n", &HelicopterParameters::rotor_torque_coeff_m_per_sqrt_n,
                     "C^M of Q_M = C^M T_M^1.5 + D^M, eq (12) [m/sqrt(N)]")
      .def_readwrite("rotor_torque_offset_nm", &HelicopterParameters::rotor_torque_offset_nm,
                     "D^M of eq (12) [N m]")
      .def_readwrite("thrust_main_max_n", &HelicopterParameters::thrust_main_max_n, "T_M limit [N]")
      .def_readwrite("tilt_max_rad", &HelicopterParameters::tilt_max_rad, "|a|, |b| limit [rad]")
      .def_readwrite("thrust_tail_max_n", &HelicopterParameters::thrust_tail_max_n, "|T_T| limit [N]")
      .def("weight_n", &HelicopterParameters::WeightN, "m g [N]")
      .def("validate",
           [](const HelicopterParameters& p) {
             if (const auto error = ValidateParameters(p)) throw py::value_error(*error);
           },
           "Raises ValueError naming the first non-physical field.")
      .def("__copy__", [](const HelicopterParameters& p) { return p; })
      .def("__deepcopy__", [](const HelicopterParameters& p, py::dict) { return p; });
  DefVector(params, "inertia_diag_kgm2", &HelicopterParameters::inertia_diag_kgm2,
            "diag(Ixx, Iyy, Izz), shape (3,) [kg m^2]");
  DefVector(params, "main_rotor_hub_m", &HelicopterParameters::main_rotor_hub_m,
            "h_M = (x_m, y_m, z_m), body frame, shape (3,) [m]");
  DefVector(params, "tail_rotor_hub_m", &HelicopterParameters::tail_rotor_hub_m,
            "h_T = (x_t, y_t, z_t), body frame, shape (3,) [m]");

  py::enum_<ForceModel>(m, "ForceModel", "Force model of the translational dynamics.")
      .value("paper", ForceModel::kPaper, "eq (10): thrust along body -z only")
      .value("full", ForceModel::kFull, "eq (9): every rotor force component, exact trigonometry of eq (7)");

  py::class_<PlantDynamicsParameters> dynamics(m, "PlantDynamicsParameters",
                                               "Numbers of the plant dynamics beyond the rigid body "
                                               "(docs/plant-fidelity.md); YAML plant.dynamics.");
  dynamics.def(py::init<>())
      .def_readwrite("flapping_time_constant_s", &PlantDynamicsParameters::flapping_time_constant_s, "tau_e [s]")
      .def_readwrite("servo_natural_frequency_radps", &PlantDynamicsParameters::servo_natural_frequency_radps,
                     "servo omega_n [rad/s]")
      .def_readwrite("servo_damping_ratio", &PlantDynamicsParameters::servo_damping_ratio, "servo zeta [-]")
      .def_readwrite("servo_rate_limit_thrust_main_nps", &PlantDynamicsParameters::servo_rate_limit_thrust_main_nps,
                     "|dT_M/dt| max [N/s]")
      .def_readwrite("servo_rate_limit_thrust_tail_nps", &PlantDynamicsParameters::servo_rate_limit_thrust_tail_nps,
                     "|dT_T/dt| max [N/s]")
      .def_readwrite("servo_rate_limit_tilt_radps", &PlantDynamicsParameters::servo_rate_limit_tilt_radps,
                     "|da/dt|, |db/dt| max [rad/s]")
      .def_readwrite("air_density_kgpm3", &PlantDynamicsParameters::air_density_kgpm3, "rho [kg/m^3]");
  DefVector(dynamics, "drag_area_m2", &PlantDynamicsParameters::drag_area_m2,
            "fuselage drag areas (S_x, S_y, S_z), shape (3,) [m^2]");

  py::class_<PlantOptions>(m, "PlantOptions",
                           "Plant dynamics beyond the rigid body; all off (the default) is the paper's plant.")
      .def(py::init<>())
      .def_readwrite("force_model", &PlantOptions::force_model, "ForceModel.paper (eq 10) or ForceModel.full (eq 9)")
      .def_readwrite("rotor_flapping", &PlantOptions::rotor_flapping, "first-order tip-path plane lag tau_e")
      .def_readwrite("flapping_rate_coupling", &PlantOptions::flapping_rate_coupling,
                     "Gavrilets' body-rate terms in the flapping (with rotor_flapping)")
      .def_readwrite("servo_dynamics", &PlantOptions::servo_dynamics, "second-order rate-limited servos")
      .def_readwrite("fuselage_drag", &PlantOptions::fuselage_drag, "fuselage drag -1/2 rho S v|v|")
      .def_readwrite("dynamics", &PlantOptions::dynamics, "PlantDynamicsParameters");

  // --- States, inputs, disturbances ------------------------------------------------------------------------------
}

// The plant inputs, state and disturbance.
void BindPlantTypes(py::module_& m) {
  py::class_<RotorInputs> inputs(m, "RotorInputs", "Rotor inputs U = (T_M, T_T, a, b) of Section II.");
  inputs
      .def(py::init([](double t_m, double t_t, double a, double b) { return RotorInputs{t_m, t_t, a, b}; }),
           py::arg("thrust_main_n") = 0.0, py::arg("thrust_tail_n") = 0.0, py::arg("tilt_lon_rad") = 0.0,
           py::arg("tilt_lat_rad") = 0.0)
      .def_readwrite("thrust_main_n", &RotorInputs::thrust_main_n, "T_M, main-rotor thrust, >= 0 [N]")
      .def_readwrite("thrust_tail_n", &RotorInputs::thrust_tail_n,
                     "T_T, tail-rotor thrust, positive toward body -y, eq (8) [N]")
      .def_readwrite("tilt_lon_rad", &RotorInputs::tilt_lon_rad, "a, longitudinal tip-path-plane tilt [rad]")
      .def_readwrite("tilt_lat_rad", &RotorInputs::tilt_lat_rad, "b, lateral tip-path-plane tilt [rad]")
      .def("to_array", [](const RotorInputs& u) -> Vec4 { return InputsToVec(u); },
           "(T_M [N], T_T [N], a [rad], b [rad]), shape (4,)")
      .def_static("from_array", [](py::handle a) { return AsRotorInputs(a, "array"); },
                  "From (T_M [N], T_T [N], a [rad], b [rad]), shape (4,)")
      .def("__repr__", [](const RotorInputs& u) {
        return "RotorInputs(thrust_main_n=" + std::string(py::repr(py::float_(u.thrust_main_n))) +
               ", thrust_tail_n=" + std::string(py::repr(py::float_(u.thrust_tail_n))) +
               ", tilt_lon_rad=" + std::string(py::repr(py::float_(u.tilt_lon_rad))) +
               ", tilt_lat_rad=" + std::string(py::repr(py::float_(u.tilt_lat_rad))) + ")";
      });

  py::class_<PlantState> state(m, "PlantState",
                               "Plant state. velocity_ned_mps is V of eqs (1)-(2): with a kinematic wind the "
                               "ground velocity is V + V_wind. Flat layout (to_array): P, V, eta, omega (12), then "
                               "flap (2), servo position (4), servo rate (4).");
  state.def(py::init<>())
      .def(py::init([](py::handle p, py::handle v, py::handle eta, py::handle omega) {
             PlantState x;
             x.position_ned_m = ToVec<3>(p, "position_ned_m");
             x.velocity_ned_mps = ToVec<3>(v, "velocity_ned_mps");
             x.euler_rad = ToVec<3>(eta, "euler_rad");
             x.omega_body_radps = ToVec<3>(omega, "omega_body_radps");
             return x;
           }),
           py::arg("position_ned_m"), py::arg("velocity_ned_mps") = Vec3::Zero(),
           py::arg("euler_rad") = Vec3::Zero(), py::arg("omega_body_radps") = Vec3::Zero())
      .def("to_array", [](const PlantState& x, bool with_actuators) {
             return StateToArray(x, with_actuators ? kAllStates : kRigidStates);
           },
           py::arg("with_actuators") = true,
           "Shape (22,) (P, V, eta, omega, flap, servo position, servo rate) or (12,) without the actuators")
      .def_static("from_array", [](py::handle a) { return StateFromArray(a, "array"); },
                  "From an array of shape (12,) or (22,); missing actuator states are zero")
      .def("all_finite", &PlantState::AllFinite)
      .def("__copy__", [](const PlantState& x) { return x; })
      .def("__deepcopy__", [](const PlantState& x, py::dict) { return x; });
  DefVector(state, "position_ned_m", &PlantState::position_ned_m, "P, NED, shape (3,) [m]");
  DefVector(state, "velocity_ned_mps", &PlantState::velocity_ned_mps, "V of eqs (1)-(2), NED, shape (3,) [m/s]");
  DefVector(state, "euler_rad", &PlantState::euler_rad, "eta = (phi, theta, psi), shape (3,) [rad]");
  DefVector(state, "omega_body_radps", &PlantState::omega_body_radps, "omega^b = (p, q, r), shape (3,) [rad/s]");
  DefVector(state, "flap_rad", &PlantState::flap_rad, "realised tilts (a, b) (rotor_flapping), shape (2,) [rad]");
  DefVector(state, "servo_position", &PlantState::servo_position,
            "servo positions (T_M [N], T_T [N], a [rad], b [rad]) (servo_dynamics), shape (4,)");
  DefVector(state, "servo_rate", &PlantState::servo_rate, "servo rates, units per second, shape (4,)");

  py::class_<Disturbance> disturbance(m, "Disturbance", "External disturbances acting on the plant.");
  disturbance.def(py::init<>())
      .def(py::init([](py::handle wk, py::handle wa, py::handle f, py::handle t) {
             Disturbance d;
             d.wind_kinematic_ned_mps = ToVec<3>(wk, "wind_kinematic_ned_mps");
             d.wind_air_ned_mps = ToVec<3>(wa, "wind_air_ned_mps");
             d.force_ned_n = ToVec<3>(f, "force_ned_n");
             d.torque_body_nm = ToVec<3>(t, "torque_body_nm");
             return d;
           }),
           py::arg("wind_kinematic_ned_mps") = Vec3::Zero(), py::arg("wind_air_ned_mps") = Vec3::Zero(),
           py::arg("force_ned_n") = Vec3::Zero(), py::arg("torque_body_nm") = Vec3::Zero());
  DefVector(disturbance, "wind_kinematic_ned_mps", &Disturbance::wind_kinematic_ned_mps,
            "wind added to the kinematics, Pdot = V + V_wind (the paper's gust), shape (3,) [m/s]");
  DefVector(disturbance, "wind_air_ned_mps", &Disturbance::wind_air_ned_mps,
            "air velocity acting through the fuselage drag only, shape (3,) [m/s]");
  DefVector(disturbance, "force_ned_n", &Disturbance::force_ned_n, "additional force, NED, shape (3,) [N]");
  DefVector(disturbance, "torque_body_nm", &Disturbance::torque_body_nm, "additional body torque, shape (3,) [N m]");

  // --- Plant functions -------------------------------------------------------------------------------------------
}

// The plant derivative, the rotor forces and the hover trim.
void BindPlantFunctions(py::module_& m) {
  m.def(
      "plant_derivative",
      [](const HelicopterParameters& p, py::handle state_obj, py::handle inputs_obj,
         const std::optional<Disturbance>& d, const std::optional<PlantOptions>& options) -> py::object {
        int size = 0;
        const PlantState x = AsState(state_obj, "state", &size);
        const RotorInputs u = AsRotorInputs(inputs_obj, "inputs");
        const PlantState dx = PlantDerivative(p, options.value_or(PlantOptions{}), x, u, d.value_or(Disturbance{}));
        if (size == 0) return py::cast(dx);
        return StateToArray(dx, size);
      },
      py::arg("params"), py::arg("state"), py::arg("inputs"), py::arg("disturbance") = py::none(),
      py::arg("options") = py::none(),
      "Time derivative of the plant state, eqs (1)-(4) (and the actuator states of the enabled options).\n\n"
      "state: PlantState, or an array of shape (12,) / (22,) (then the derivative is an array of the same shape);\n"
      "inputs: RotorInputs or (T_M [N], T_T [N], a [rad], b [rad]); disturbance: Disturbance (default none);\n"
      "options: PlantOptions (default: the paper's plant). Units per second of each state.");
  m.def(
      "plant_step",
      [](const HelicopterParameters& p, py::handle state_obj, py::handle inputs_obj, double step_s,
         const std::optional<Disturbance>& d, const std::optional<PlantOptions>& options) -> py::object {
        if (!(step_s > 0.0)) throw py::value_error("step_s must be positive");
        int size = 0;
        const PlantState x = AsState(state_obj, "state", &size);
        const RotorInputs u = AsRotorInputs(inputs_obj, "inputs");
        const PlantOptions o = options.value_or(PlantOptions{});
        const Disturbance dist = d.value_or(Disturbance{});
        const PlantState next = Rk4Step(
            [&](double, const PlantState& s) { return PlantDerivative(p, o, s, u, dist); }, 0.0, x, step_s);
        if (size == 0) return py::cast(next);
        return StateToArray(next, size);
      },
      py::arg("params"), py::arg("state"), py::arg("inputs"), py::arg("step_s"), py::arg("disturbance") = py::none(),
      py::arg("options") = py::none(),
      "One classical RK4 step of plant_derivative over step_s [s] with inputs and disturbance held (the "
      "simulator's integrator). Same state conventions as plant_derivative.");
  m.def("main_rotor_thrust_body",
        [](py::handle u) -> Vec3 { return MainRotorThrustBody(AsRotorInputs(u, "inputs")); }, py::arg("inputs"),
        "Main-rotor thrust vector in the body frame, eq (7) with exact trigonometry, shape (3,) [N].");
  m.def("main_rotor_reaction_torque", &MainRotorReactionTorque, py::arg("params"), py::arg("thrust_main_n"),
        "Q_M = C^M T_M^1.5 + D^M, eq (12) [N m].");
  m.def(
      "body_force",
      [](const HelicopterParameters& p, ForceModel model, py::handle euler, py::handle u) -> Vec3 {
        return BodyForce(p, model, ToVec<3>(euler, "euler_rad"), AsRotorInputs(u, "inputs"));
      },
      py::arg("params"), py::arg("force_model"), py::arg("euler_rad"), py::arg("inputs"),
      "Body-frame force f^b including gravity: eq (10) (ForceModel.paper) or eq (9) (ForceModel.full), "
      "shape (3,) [N].");
  m.def(
      "body_torque",
      [](const HelicopterParameters& p, py::handle u) -> Vec3 { return BodyTorque(p, AsRotorInputs(u, "inputs")); },
      py::arg("params"), py::arg("inputs"),
      "Body torque tau^b of eqs (11)-(12): hub moment + h_M x T_M + h_T x T_T, shape (3,) [N m].");
  m.def(
      "torque_input_map",
      [](const HelicopterParameters& p, double thrust_main_n) {
        const TorqueInputMap map = ComputeTorqueInputMap(p, thrust_main_n);
        return py::make_tuple(Mat3(map.a), Vec3(map.b));
      },
      py::arg("params"), py::arg("thrust_main_n"),
      "(A, B) of eq (13), tau = A(T_M) (a, b, T_T) + B(T_M): A of shape (3, 3) [N m/rad, N m/rad, m], B of "
      "shape (3,) [N m].");

  py::class_<HoverTrim>(m, "HoverTrim", "Hover equilibrium of eqs (1)-(12) at zero velocity and body rates.")
      .def_readonly("inputs", &HoverTrim::inputs, "RotorInputs at the equilibrium")
      .def_readonly("roll_rad", &HoverTrim::roll_rad, "phi [rad]")
      .def_readonly("pitch_rad", &HoverTrim::pitch_rad, "theta [rad]")
      .def_readonly("residual_norm", &HoverTrim::residual_norm, "|(Vdot, omega_dot)| [m/s^2, rad/s^2]")
      .def_readonly("iterations", &HoverTrim::iterations)
      .def_readonly("converged", &HoverTrim::converged)
      .def(
          "state",
          [](const HoverTrim& t, py::handle position, double yaw_rad) {
            PlantState x;
            x.position_ned_m = ToVec<3>(position, "position_ned_m");
            x.euler_rad = Vec3(t.roll_rad, t.pitch_rad, yaw_rad);
            return x;
          },
          py::arg("position_ned_m") = Vec3::Zero(), py::arg("yaw_rad") = 0.0,
          "The trimmed PlantState at a position [m] and yaw [rad] (the trim does not depend on either).");
  m.def(
      "hover_trim",
      [](const HelicopterParameters& p, ForceModel model, double yaw_rad, int max_iterations, double tolerance) {
        if (const auto error = ValidateParameters(p)) throw py::value_error("params: " + *error);
        TrimOptions o;
        o.yaw_rad = yaw_rad;
        o.max_iterations = max_iterations;
        o.tolerance = tolerance;
        return SolveHoverTrim(p, model, o);
      },
      py::arg("params") = HelicopterParameters{}, py::arg("force_model") = ForceModel::kPaper,
      py::arg("yaw_rad") = 0.0, py::arg("max_iterations") = 50, py::arg("tolerance") = 1e-12,
      "Solves (Vdot, omega_dot) = 0 for (T_M, T_T, a, b, phi, theta) by Newton's method on the exact equations. "
      "yaw_rad [rad] is held fixed.");
}

}  // namespace

void BindModel(py::module_& m) {
  BindVehicleAndPlantOptions(m);
  BindPlantTypes(m);
  BindPlantFunctions(m);
}

}  // namespace helitrack::python
