// References and controllers as step-by-step objects, and the controller interface subclassable from Python: a
// Python controller is flown by the C++ simulator through the same TrackingController seam as the built-in ones.
#include <exception>
#include <string>

#include "common.hpp"
#include "control_bindings.hpp"
#include "helitrack/control/controller.hpp"
#include "helitrack/control/reference.hpp"
#include "helitrack/sim/simulation.hpp"

namespace helitrack::python {
namespace {

ControllerOutput AsControllerOutput(py::handle obj) {
  if (py::isinstance<ControllerOutput>(obj)) return obj.cast<ControllerOutput>();
  ControllerOutput out;
  out.inputs = AsRotorInputs(obj, "step() result");
  return out;
}

}  // namespace

double PyTrackingController::SamplePeriod() const {
  py::gil_scoped_acquire gil;
  const py::function f = py::get_override(static_cast<const TrackingController*>(this), "sample_period");
  if (!f) throw py::type_error("a TrackingController subclass must define sample_period(self) -> float [s]");
  return f().cast<double>();
}

void PyTrackingController::Reset() noexcept {
  py::gil_scoped_acquire gil;
  try {
    error_ = nullptr;
    const py::function f = py::get_override(static_cast<const TrackingController*>(this), "reset");
    if (f) f();
  } catch (...) {
    error_ = std::current_exception();
  }
}

ControlStatus PyTrackingController::Step(const Measurement& measurement, const ReferenceSample& reference,
                                         ControllerOutput* output) noexcept {
  // A Python error stops the Python code for the rest of the flight: the simulator gets a safe output (no thrust,
  // status invalid_input) and simulate() raises the error when the flight ends.
  if (error_) {
    *output = ControllerOutput{};
    output->status = ControlStatus::kInvalidInput;
    return output->status;
  }
  py::gil_scoped_acquire gil;
  try {
    const py::function f = py::get_override(static_cast<const TrackingController*>(this), "step");
    if (!f) {
      throw py::type_error("a TrackingController subclass must define step(self, measurement, reference) -> "
                           "ControllerOutput | RotorInputs | array (T_M, T_T, a, b)");
    }
    // Copies, so that a Python object kept by the user never refers to the simulator's stack.
    *output = AsControllerOutput(f(Measurement(measurement), ReferenceSample(reference)));
    return output->status;
  } catch (...) {
    error_ = std::current_exception();
    *output = ControllerOutput{};
    output->status = ControlStatus::kInvalidInput;
    return output->status;
  }
}

void PyTrackingController::RethrowPending() {
  if (!error_) return;
  std::exception_ptr error = error_;
  error_ = nullptr;
  std::rethrow_exception(error);
}

void RethrowControllerError(TrackingController& controller) {
  if (auto* py_controller = dynamic_cast<PyTrackingController*>(&controller)) py_controller->RethrowPending();
}

void BindControl(py::module_& m) {
  py::enum_<ControlStatus>(m, "ControlStatus", "Status of a control step.")
      .value("ok", ControlStatus::kOk)
      .value("saturated", ControlStatus::kSaturated, "a limit was applied to the output")
      .value("solver_iteration_limit", ControlStatus::kSolverIterationLimit,
             "an iterative solver hit its cap; the output is its best feasible iterate")
      .value("infeasible", ControlStatus::kInfeasible, "no solution; the output is the safe fallback")
      .value("invalid_input", ControlStatus::kInvalidInput, "non-finite input; the output is the safe fallback");
  m.def("is_usable", &IsUsable, py::arg("status"), "True when the output can be used as computed (ok, saturated).");

  py::class_<ReferenceSample> reference(m, "ReferenceSample", "The reference at one instant (NED).");
  reference.def(py::init<>())
      .def_readwrite("yaw_rad", &ReferenceSample::yaw_rad, "psi_d [rad]")
      .def_readwrite("yaw_rate_radps", &ReferenceSample::yaw_rate_radps, "psi_d_dot [rad/s]");
  DefVector(reference, "position_ned_m", &ReferenceSample::position_ned_m, "P_d, shape (3,) [m]");
  DefVector(reference, "velocity_ned_mps", &ReferenceSample::velocity_ned_mps, "P_d_dot, shape (3,) [m/s]");
  DefVector(reference, "acceleration_ned_mps2", &ReferenceSample::acceleration_ned_mps2,
            "P_d_ddot, shape (3,) [m/s^2]");
  DefVector(reference, "jerk_ned_mps3", &ReferenceSample::jerk_ned_mps3, "P_d_dddot, shape (3,) [m/s^3]");

  py::class_<Measurement> measurement(m, "Measurement",
                                      "What a controller measures at one sample: full state feedback with the "
                                      "ground velocity Pdot = V + V_wind.");
  measurement.def(py::init<>()).def_readwrite("time_s", &Measurement::time_s, "t [s]");
  DefVector(measurement, "position_ned_m", &Measurement::position_ned_m, "P, shape (3,) [m]");
  DefVector(measurement, "velocity_ned_mps", &Measurement::velocity_ned_mps, "ground velocity Pdot, shape (3,) [m/s]");
  DefVector(measurement, "euler_rad", &Measurement::euler_rad, "(phi, theta, psi), shape (3,) [rad]");
  DefVector(measurement, "omega_body_radps", &Measurement::omega_body_radps, "(p, q, r), shape (3,) [rad/s]");
  m.def("measure_state", &MeasureState, py::arg("state"), py::arg("disturbance") = Disturbance{},
        py::arg("time_s") = 0.0,
        "The simulator's measurement of a plant state: perfect full-state feedback with ground velocity.");

  py::class_<ControllerOutput> output(m, "ControllerOutput", "What a controller outputs at one sample.");
  output
      .def(py::init([](py::handle inputs, py::handle euler_desired, bool saturated, ControlStatus status) {
             ControllerOutput o;
             if (!inputs.is_none()) o.inputs = AsRotorInputs(inputs, "inputs");
             o.euler_desired_rad = ToVec<3>(euler_desired, "euler_desired_rad");
             o.saturated = saturated;
             o.status = status;
             return o;
           }),
           py::arg("inputs") = py::none(), py::arg("euler_desired_rad") = Vec3::Zero(), py::arg("saturated") = false,
           py::arg("status") = ControlStatus::kOk)
      .def_readwrite("inputs", &ControllerOutput::inputs, "commanded RotorInputs (T_M, T_T, a, b)")
      .def_readwrite("saturated", &ControllerOutput::saturated, "a limit was applied in this sample")
      .def_readwrite("status", &ControllerOutput::status, "ControlStatus");
  DefVector(output, "euler_desired_rad", &ControllerOutput::euler_desired_rad,
            "attitude the inner loop tracks, shape (3,) [rad]");

  py::class_<TrackingController, PyTrackingController>(
      m, "TrackingController",
      "A tracking controller called once per sample at its own fixed period. Subclass it in Python and define\n"
      "sample_period(self) -> float [s], step(self, measurement, reference) -> ControllerOutput | RotorInputs |\n"
      "array (T_M [N], T_T [N], a [rad], b [rad]), and optionally reset(self); call TrackingController.__init__.\n"
      "simulate(scenario, controller=...) then flies it (the simulator takes the GIL at every step). An exception\n"
      "in step() makes the simulator use a safe output (no thrust) and is raised by simulate() at the end.")
      .def(py::init<>())
      .def("sample_period", &TrackingController::SamplePeriod, "The period at which step() must be called [s].")
      .def("reset", &TrackingController::Reset, "Clears every internal state (integrators, holds, warm starts).")
      .def(
          "step",
          [](TrackingController& c, const Measurement& measurement, const ReferenceSample& reference) {
            ControllerOutput out;
            c.Step(measurement, reference, &out);
            return out;
          },
          py::arg("measurement"), py::arg("reference"),
          "One control step: the commanded rotor inputs, inside the vehicle limits, and the status.");

  m.def(
      "_step_loop",
      [](TrackingController& c, const Measurement& measurement, const ReferenceSample& reference, long calls) {
        ControllerOutput out;
        for (long i = 0; i < calls; ++i) c.Step(measurement, reference, &out);
        return out;
      },
      py::arg("controller"), py::arg("measurement"), py::arg("reference"), py::arg("calls"),
      "Benchmark helper (python/bench): `calls` steps in a C++ loop, the reference for the cost of step() from "
      "Python.");

  py::class_<Trajectory>(m, "Trajectory", "A reference trajectory with analytic derivatives.")
      .def("sample", &Trajectory::Sample, py::arg("time_s"), "The ReferenceSample at time_s [s].");
  py::class_<HelixTrajectory, Trajectory>(
      m, "HelixTrajectory",
      "The ascending helix of Section V: P_d = c + (r cos(w t + phi0), r sin(w t + phi0), -v_climb t).")
      .def(py::init([](double radius_m, double angular_rate_radps, double climb_rate_mps, py::handle center,
                       double phase_rad, double yaw_rad) {
             HelixSettings s;
             s.radius_m = radius_m;
             s.angular_rate_radps = angular_rate_radps;
             s.climb_rate_mps = climb_rate_mps;
             s.center_ned_m = ToVec<3>(center, "center_ned_m");
             s.phase_rad = phase_rad;
             s.yaw_rad = yaw_rad;
             return HelixTrajectory(s);
           }),
           py::arg("radius_m") = 2.0, py::arg("angular_rate_radps") = 1.0 / 3.0, py::arg("climb_rate_mps") = 1.0,
           py::arg("center_ned_m") = Vec3(0.0, 0.0, -1.0), py::arg("phase_rad") = 0.0, py::arg("yaw_rad") = 0.0);
  py::class_<HoverTrajectory, Trajectory>(m, "HoverTrajectory", "Hold a point [m] with a fixed yaw [rad].")
      .def(py::init([](py::handle point, double yaw_rad) {
             return HoverTrajectory(ToVec<3>(point, "position_ned_m"), yaw_rad);
           }),
           py::arg("position_ned_m"), py::arg("yaw_rad") = 0.0);
  py::class_<LineTrajectory, Trajectory>(m, "LineTrajectory",
                                         "Straight line at constant velocity [m/s] from a start point [m].")
      .def(py::init([](py::handle start, py::handle velocity, double yaw_rad) {
             return LineTrajectory(ToVec<3>(start, "start_ned_m"), ToVec<3>(velocity, "velocity_ned_mps"), yaw_rad);
           }),
           py::arg("start_ned_m"), py::arg("velocity_ned_mps"), py::arg("yaw_rad") = 0.0);
}

}  // namespace helitrack::python
