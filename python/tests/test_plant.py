"""The plant of Section II from Python: plant_derivative against an independent NumPy transcription of eqs (1)-(12),
the hover trim against the CLI's `helitrack trim --json` (the C++ solver, to the last digit) and against the
equilibrium condition, finite differences of the derivative, and RK4 on an analytic free fall."""
import json

import numpy as np
import pytest

import helitrack

PARAMS = helitrack.HelicopterParameters()  # the paper's Section V values (X-Cell 60)


def rotation_body_to_ned(phi, theta, psi):
    """ZYX Euler angles, eq (5): R = Rz(psi) Ry(theta) Rx(phi)."""
    cf, sf, ct, st, cp, sp = np.cos(phi), np.sin(phi), np.cos(theta), np.sin(theta), np.cos(psi), np.sin(psi)
    rz = np.array([[cp, -sp, 0], [sp, cp, 0], [0, 0, 1]])
    ry = np.array([[ct, 0, st], [0, 1, 0], [-st, 0, ct]])
    rx = np.array([[1, 0, 0], [0, cf, -sf], [0, sf, cf]])
    return rz @ ry @ rx


def euler_rate_matrix(phi, theta):
    """eq (6): eta_dot = H(eta) omega."""
    return np.array([[1, np.sin(phi) * np.tan(theta), np.cos(phi) * np.tan(theta)],
                     [0, np.cos(phi), -np.sin(phi)],
                     [0, np.sin(phi) / np.cos(theta), np.cos(phi) / np.cos(theta)]])


def oracle_derivative(p, x, u, wind=np.zeros(3), force=np.zeros(3), torque=np.zeros(3), full=False):
    """Eqs (1)-(4) with the force of eq (10) (or (9) with full=True) and the torque of eqs (7), (8), (11), (12)."""
    pos, vel, eta, omega = x[0:3], x[3:6], x[6:9], x[9:12]
    t_m, t_t, a, b = u
    m, g = p.mass_kg, p.gravity_mps2
    inertia = np.array(p.inertia_diag_kgm2)
    r = rotation_body_to_ned(*eta)
    thrust = t_m * np.array([-np.sin(a) * np.cos(b), np.cos(a) * np.sin(b), -np.cos(a) * np.cos(b)])  # eq (7)
    tail = np.array([0.0, -t_t, 0.0])  # eq (8)
    rotor_force = thrust + tail if full else np.array([0.0, 0.0, -t_m])  # eq (9) / eq (10)
    q_m = p.rotor_torque_coeff_m_per_sqrt_n * max(t_m, 0.0) ** 1.5 + p.rotor_torque_offset_nm  # eq (12)
    c_m = p.hub_stiffness_nm_per_rad
    hub = np.array([c_m * b - q_m * np.sin(a) * np.cos(b), c_m * a + q_m * np.sin(b) * np.cos(a),
                    -q_m * np.cos(a) * np.cos(b)])  # eq (12)
    tau = hub + np.cross(p.main_rotor_hub_m, thrust) + np.cross(p.tail_rotor_hub_m, tail) + torque  # eq (11)
    dx = np.empty(12)
    dx[0:3] = vel + wind  # eq (1) with the kinematic wind
    dx[3:6] = (r @ rotor_force + force) / m + np.array([0.0, 0.0, g])  # eq (2)
    dx[6:9] = euler_rate_matrix(eta[0], eta[1]) @ omega  # eq (3)
    dx[9:12] = (-np.cross(omega, inertia * omega) + tau) / inertia  # eq (4)
    return dx


def random_cases(count, seed=20261215):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        x = np.concatenate([rng.uniform(-5, 5, 3), rng.uniform(-3, 3, 3), rng.uniform(-0.6, 0.6, 3),
                            rng.uniform(-2, 2, 3)])
        u = np.array([rng.uniform(0, 200), rng.uniform(-27, 27), rng.uniform(-0.17, 0.17), rng.uniform(-0.17, 0.17)])
        yield x, u, rng.uniform(-2, 2, 3), rng.uniform(-20, 20, 3), rng.uniform(-3, 3, 3)


@pytest.mark.parametrize("full", [False, True])
def test_derivative_equals_the_numpy_transcription_of_eqs_1_to_12(full):
    options = helitrack.PlantOptions()
    options.force_model = helitrack.ForceModel.full if full else helitrack.ForceModel.paper
    for x, u, wind, force, torque in random_cases(25):
        d = helitrack.Disturbance(wind_kinematic_ned_mps=wind, force_ned_n=force, torque_body_nm=torque)
        mine = helitrack.plant_derivative(PARAMS, x, u, d, options)
        expected = oracle_derivative(PARAMS, x, u, wind, force, torque, full)
        assert mine.shape == (12,)
        np.testing.assert_allclose(mine, expected, rtol=1e-12, atol=1e-12)


def test_typed_state_and_array_give_the_same_derivative():
    for x, u, wind, _, _ in random_cases(5, seed=7):
        d = helitrack.Disturbance(wind_kinematic_ned_mps=wind)
        state = helitrack.PlantState.from_array(x)
        inputs = helitrack.RotorInputs(*u)
        typed = helitrack.plant_derivative(PARAMS, state, inputs, d)
        assert isinstance(typed, helitrack.PlantState)
        np.testing.assert_array_equal(typed.to_array(with_actuators=False), helitrack.plant_derivative(PARAMS, x, u, d))
        full = helitrack.plant_derivative(PARAMS, state.to_array(), u, d)
        assert full.shape == (22,)
        np.testing.assert_array_equal(full[12:], np.zeros(10))  # actuator states are off in the paper's plant


def test_rotor_force_and_torque_functions_match_eqs_7_to_12():
    for x, u, _, _, _ in random_cases(10, seed=3):
        t_m, t_t, a, b = u
        thrust = helitrack.main_rotor_thrust_body(u)
        np.testing.assert_allclose(thrust, t_m * np.array([-np.sin(a) * np.cos(b), np.cos(a) * np.sin(b),
                                                           -np.cos(a) * np.cos(b)]), rtol=1e-14, atol=1e-12)
        r = rotation_body_to_ned(*x[6:9])
        gravity_body = r.T @ np.array([0, 0, PARAMS.weight_n()])
        np.testing.assert_allclose(helitrack.body_force(PARAMS, helitrack.ForceModel.paper, x[6:9], u),
                                   np.array([0, 0, -t_m]) + gravity_body, rtol=1e-13, atol=1e-12)
        np.testing.assert_allclose(helitrack.body_force(PARAMS, helitrack.ForceModel.full, x[6:9], u),
                                   thrust + np.array([0, -t_t, 0]) + gravity_body, rtol=1e-13, atol=1e-12)
        # The torque is the angular acceleration of eq (4) at zero body rate, times the inertia.
        at_rest = x.copy()
        at_rest[9:12] = 0.0
        expected = oracle_derivative(PARAMS, at_rest, u)[9:12] * np.array(PARAMS.inertia_diag_kgm2)
        np.testing.assert_allclose(helitrack.body_torque(PARAMS, u), expected, rtol=1e-12, atol=1e-12)
        assert helitrack.main_rotor_reaction_torque(PARAMS, t_m) == pytest.approx(
            PARAMS.rotor_torque_coeff_m_per_sqrt_n * t_m ** 1.5 + PARAMS.rotor_torque_offset_nm, rel=1e-14)


def test_torque_input_map_is_the_first_order_expansion_of_the_torque():
    """eq (13): tau(a, b, T_T) = A (a, b, T_T) + B, exact in T_T and first order in the tilts."""
    t_m = 85.0
    a_map, b_map = helitrack.torque_input_map(PARAMS, t_m)
    assert a_map.shape == (3, 3) and b_map.shape == (3,)
    v = np.array([1e-4, -2e-4, 3.0])
    torque = helitrack.body_torque(PARAMS, [t_m, v[2], v[0], v[1]])
    np.testing.assert_allclose(a_map @ v + b_map, torque, rtol=0, atol=1e-5)


@pytest.mark.parametrize("model", ["paper", "full"])
def test_hover_trim_equals_the_cli_trim_to_the_last_digit(run_cli, model):
    trim_json = json.loads(run_cli("trim", "--fidelity", model, "--json").stdout)
    trim = helitrack.hover_trim(PARAMS, getattr(helitrack.ForceModel, model))
    assert trim.converged
    assert [trim.inputs.thrust_main_n, trim.inputs.thrust_tail_n, trim.inputs.tilt_lon_rad,
            trim.inputs.tilt_lat_rad, trim.roll_rad, trim.pitch_rad] == [
        trim_json["T_M"], trim_json["T_T"], trim_json["a"], trim_json["b"], trim_json["phi"], trim_json["theta"]]


@pytest.mark.parametrize("model", [helitrack.ForceModel.paper, helitrack.ForceModel.full])
def test_derivative_vanishes_at_the_hover_trim(model):
    trim = helitrack.hover_trim(PARAMS, model, yaw_rad=0.3)
    options = helitrack.PlantOptions()
    options.force_model = model
    x = trim.state(position_ned_m=[1.0, -2.0, -5.0], yaw_rad=0.3).to_array(with_actuators=False)
    dx = helitrack.plant_derivative(PARAMS, x, trim.inputs, options=options)
    np.testing.assert_allclose(dx, np.zeros(12), atol=1e-10)
    # And it is a strict equilibrium: 1 % more thrust accelerates the vehicle upward (NED -z).
    more = trim.inputs.to_array() * np.array([1.01, 1, 1, 1])
    assert helitrack.plant_derivative(PARAMS, x, more, options=options)[5] < -0.05


def central_jacobian(x, u0, step):
    jac = np.empty((12, 4))
    for j in range(4):
        du = np.zeros(4)
        du[j] = step[j]
        jac[:, j] = (helitrack.plant_derivative(PARAMS, x, u0 + du) -
                     helitrack.plant_derivative(PARAMS, x, u0 - du)) / (2 * step[j])
    return jac


def test_finite_differences_at_the_trim_match_the_analytic_input_gains():
    """At the trim, d(Vdot)/d(T_M) = R(eta) (0, 0, -1) / m (eq 2 with eq 10); at zero tilt, the first-order map of
    eq (13) is the exact Jacobian: d(omega_dot)/d(a, b, T_T) = I^-1 A(T_M). Central differences of
    plant_derivative."""
    trim = helitrack.hover_trim(PARAMS)
    x = trim.state().to_array(with_actuators=False)
    u_trim = trim.inputs.to_array()
    step = np.array([1e-3, 1e-5, 1e-7, 1e-7])
    jac = central_jacobian(x, u_trim, step)
    r = rotation_body_to_ned(*x[6:9])
    np.testing.assert_allclose(jac[3:6, 0], r @ np.array([0, 0, -1.0]) / PARAMS.mass_kg, rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(jac[0:3], np.zeros((3, 4)), atol=1e-12)  # position does not see the inputs

    untilted = np.array([u_trim[0], u_trim[1], 0.0, 0.0])
    jac = central_jacobian(x, untilted, step)
    a_map, _ = helitrack.torque_input_map(PARAMS, u_trim[0])
    inertia = np.array(PARAMS.inertia_diag_kgm2)
    # Columns (a, b, T_T) of eq (13) are inputs 2, 3, 1 of U = (T_M, T_T, a, b).
    np.testing.assert_allclose(jac[9:12, [2, 3, 1]], a_map / inertia[:, None], rtol=1e-7, atol=1e-7)


def test_rk4_step_is_exact_on_free_fall():
    """With no thrust and no rotation, z(t) = z0 + v0 t + g t^2 / 2: a polynomial RK4 integrates exactly."""
    x0 = helitrack.PlantState(position_ned_m=[0, 0, -10.0], velocity_ned_mps=[1.0, 0, -2.0])
    h = 0.05
    x = x0
    for _ in range(20):
        x = helitrack.plant_step(PARAMS, x, [0, 0, 0, 0], h)
    t = 20 * h
    assert x.position_ned_m[0] == pytest.approx(1.0 * t, abs=1e-12)
    assert x.position_ned_m[2] == pytest.approx(-10.0 - 2.0 * t + 0.5 * PARAMS.gravity_mps2 * t * t, abs=1e-12)
    assert x.velocity_ned_mps[2] == pytest.approx(-2.0 + PARAMS.gravity_mps2 * t, abs=1e-12)
