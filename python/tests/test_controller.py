"""Controllers step by step from Python, and Python controllers flown by the C++ simulator through the
TrackingController interface (the pybind11 trampoline)."""
import numpy as np
import pytest

import helitrack
from conftest import CONFIG_DIR, PAPER

HOVER = {"name": "hover", "duration_s": 10.0, "vehicle": {"file": "vehicles/xcell60.yaml"},
         "initial_state": {"position_ned_m": [0.6, -0.4, -1.5]},
         "trajectory": {"type": "hover", "point_ned_m": [0.0, 0.0, -2.0]},
         "wind": {"gust": {"enabled": False}},
         "controller": {"file": "controllers/mpc_backstepping_paper.yaml"}}


def hover_scenario():
    return helitrack.scenario_from_dict(HOVER, base_dir=CONFIG_DIR)


class PdHoverController(helitrack.TrackingController):
    """A controller written in Python: PD on position to a thrust vector, PD on attitude to a body torque, and the
    torque map of eq (13) inverted for (a, b, T_T)."""

    def __init__(self, params, period_s=0.005, position_gains=(2.25, 3.0), attitude_gains=(100.0, 20.0)):
        helitrack.TrackingController.__init__(self)
        self.params, self.period_s = params, period_s
        self.kp, self.kd = position_gains
        self.k_eta, self.k_omega = attitude_gains
        self.inertia = np.array(params.inertia_diag_kgm2)
        self.steps = 0

    def sample_period(self):
        return self.period_s

    def reset(self):
        self.steps = 0

    def step(self, measurement, reference):
        self.steps += 1
        p = self.params
        accel = (self.kp * (reference.position_ned_m - measurement.position_ned_m) +
                 self.kd * (reference.velocity_ned_mps - measurement.velocity_ned_mps))
        force = p.mass_kg * (accel - np.array([0.0, 0.0, p.gravity_mps2]))  # thrust needed, NED
        thrust = float(np.linalg.norm(force))
        n = force / thrust  # body -z axis, NED, at zero yaw: (s_theta c_phi, -s_phi, c_theta c_phi) = -n
        euler_d = np.array([np.arcsin(n[1]), np.arctan2(-n[0], -n[2]), reference.yaw_rad])
        angular_accel = self.k_eta * (euler_d - measurement.euler_rad) - self.k_omega * measurement.omega_body_radps
        a_map, b_map = helitrack.torque_input_map(p, thrust)
        a, b, t_t = np.linalg.solve(a_map, self.inertia * angular_accel - b_map)
        tilt = p.tilt_max_rad
        inputs = helitrack.RotorInputs(min(thrust, p.thrust_main_max_n), float(np.clip(t_t, -27.0, 27.0)),
                                       float(np.clip(a, -tilt, tilt)), float(np.clip(b, -tilt, tilt)))
        return helitrack.ControllerOutput(inputs, euler_desired_rad=euler_d)


class Delegating(helitrack.TrackingController):
    """A Python controller that forwards each call to another controller."""

    def __init__(self, inner):
        super().__init__()
        self.inner = inner

    def sample_period(self):
        return self.inner.sample_period()

    def reset(self):
        self.inner.reset()

    def step(self, measurement, reference):
        return self.inner.step(measurement, reference)


def test_python_controller_flies_the_hover():
    scenario = hover_scenario()
    controller = PdHoverController(scenario.vehicle)
    result = helitrack.simulate(scenario, controller)
    assert not result.failed, result.failure_reason
    assert controller.steps == len(result) == 2001
    error = result["pos_error_m"]
    assert error[0] == pytest.approx(np.linalg.norm([0.6, -0.4, 0.5]), rel=1e-12)
    assert error[-1] < 1e-3  # settled on the point after 10 s (PD poles at -1.5 rad/s)
    assert np.abs(result["psi_rad"][-200:]).max() < 1e-3
    assert result.summary["scenario"]["controller"] == {"type": "python", "class": "PdHoverController"}


def test_python_controller_that_destabilises_fails_the_flight():
    """The same controller with the position loop's sign flipped: the simulator must see the Python outputs."""
    scenario = hover_scenario()
    result = helitrack.simulate(scenario, PdHoverController(scenario.vehicle, position_gains=(-2.25, 3.0)))
    assert result.failed or result["pos_error_m"][-1] > 1.0


def test_delegating_python_controller_equals_the_cpp_one_to_the_last_digit():
    scenario = helitrack.load_scenario(str(PAPER), {"duration_s": 20.0})
    direct = helitrack.simulate(scenario)
    through_python = helitrack.simulate(scenario, Delegating(scenario.make_controller()))
    assert through_python.metrics == direct.metrics
    for name in ("x_m", "y_m", "z_m", "T_M_N", "a_rad", "b_rad", "phi_d_rad"):
        np.testing.assert_array_equal(through_python[name], direct[name], err_msg=name)


def test_cpp_controller_steps_from_python_as_in_the_simulator():
    """Stepping the scenario's controller in a Python loop with plant_step reproduces simulate() exactly."""
    scenario = helitrack.load_scenario(str(PAPER), {"duration_s": 2.0, "wind.gust.enabled": False})
    reference_run = helitrack.simulate(scenario)
    controller, trajectory = scenario.make_controller(), scenario.make_trajectory()
    params, options = scenario.vehicle, scenario.plant_options
    period, h = controller.sample_period(), scenario.plant_step_s
    substeps = round(period / h)
    state = scenario.initial_state
    controller.reset()
    positions = []
    for k in range(len(reference_run)):
        t = k * period
        positions.append(state.position_ned_m.copy())
        out = controller.step(helitrack.measure_state(state, time_s=t), trajectory.sample(t))
        assert helitrack.is_usable(out.status)
        for _ in range(substeps):
            state = helitrack.plant_step(params, state, out.inputs, period / substeps, options=options)
    np.testing.assert_allclose(np.array(positions), np.stack([reference_run[c] for c in ("x_m", "y_m", "z_m")], 1),
                               rtol=0, atol=1e-12)


def test_controller_step_is_deterministic_after_reset():
    scenario = helitrack.load_scenario(str(PAPER))
    controller, trajectory = scenario.make_controller(), scenario.make_trajectory()
    m = helitrack.measure_state(scenario.initial_state)
    first = controller.step(m, trajectory.sample(0.0)).inputs.to_array()
    controller.step(m, trajectory.sample(0.0))
    controller.reset()
    np.testing.assert_array_equal(controller.step(m, trajectory.sample(0.0)).inputs.to_array(), first)
    assert 0.0 < first[0] <= scenario.vehicle.thrust_main_max_n


def test_exception_in_python_step_is_raised_by_simulate():
    class Broken(PdHoverController):
        def step(self, measurement, reference):
            if measurement.time_s > 0.5:
                raise ZeroDivisionError("from the Python controller")
            return super().step(measurement, reference)

    scenario = hover_scenario()
    with pytest.raises(ZeroDivisionError, match="from the Python controller"):
        helitrack.simulate(scenario, Broken(scenario.vehicle))
    # The interpreter and the module are still fine.
    assert not helitrack.simulate(scenario, PdHoverController(scenario.vehicle)).failed


def test_python_controller_without_step_or_with_a_bad_output_raises():
    class NoStep(helitrack.TrackingController):
        def sample_period(self):
            return 0.005

    class BadOutput(NoStep):
        def step(self, measurement, reference):
            return [1.0, 2.0]

    scenario = hover_scenario()
    with pytest.raises(TypeError, match="step"):
        helitrack.simulate(scenario, NoStep())
    with pytest.raises(ValueError, match=r"expected shape \(4,\)"):
        helitrack.simulate(scenario, BadOutput())


def test_controller_period_must_fit_the_plant_step():
    scenario = hover_scenario()
    with pytest.raises(helitrack.ConfigError, match=r"controller\.sample_period\(\).*whole multiple of plant\.step_s"):
        helitrack.simulate(scenario, PdHoverController(scenario.vehicle, period_s=0.0025))
