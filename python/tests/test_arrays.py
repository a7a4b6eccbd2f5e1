"""Arrays given to the module are checked: a wrong shape or dtype is a ValueError naming the argument and the
expected shape, never a silent reinterpretation or a crash."""
import numpy as np
import pytest

import helitrack

PARAMS = helitrack.HelicopterParameters()
TRIM = helitrack.hover_trim(PARAMS)


@pytest.mark.parametrize("state, message", [
    (np.zeros(5), r"state: expected shape \(12,\).*or \(22,\).*got \(5,\)"),
    (np.zeros((2, 12)), r"state: expected shape \(12,\).*got \(2, 12\)"),
    (np.zeros(12, dtype=complex), r"state: expected real numbers \(float64\), got dtype complex128"),
    (np.array(["a"] * 12), r"state: expected real numbers"),
    ("not an array", r"state: expected real numbers"),
])
def test_plant_derivative_rejects_bad_states(state, message):
    with pytest.raises(ValueError, match=message):
        helitrack.plant_derivative(PARAMS, state, TRIM.inputs)


@pytest.mark.parametrize("inputs", [np.zeros(3), np.zeros(5), [[1, 2, 3, 4]]])
def test_plant_derivative_rejects_bad_inputs(inputs):
    with pytest.raises(ValueError, match=r"inputs \(T_M, T_T, a, b\): expected shape \(4,\)"):
        helitrack.plant_derivative(PARAMS, np.zeros(12), inputs)


def test_vector_fields_check_their_shape_and_are_views():
    state = helitrack.PlantState()
    with pytest.raises(ValueError, match=r"PlantState\.position_ned_m: expected shape \(3,\), got \(2,\)"):
        state.position_ned_m = [1.0, 2.0]
    with pytest.raises(ValueError, match=r"PlantState\.servo_position: expected shape \(4,\), got \(3,\)"):
        state.servo_position = np.ones(3)
    with pytest.raises(ValueError, match=r"HelicopterParameters\.inertia_diag_kgm2: expected shape \(3,\)"):
        PARAMS.inertia_diag_kgm2 = np.eye(3)
    state.position_ned_m = np.array([1, 2, 3], dtype=np.int32)  # integers are converted
    state.velocity_ned_mps[2] = -4.0  # a view: writes reach the object
    np.testing.assert_array_equal(state.to_array()[:6], [1.0, 2.0, 3.0, 0.0, 0.0, -4.0])
    assert state.position_ned_m.dtype == np.float64


def test_other_functions_check_shapes():
    with pytest.raises(ValueError, match=r"euler_rad: expected shape \(3,\)"):
        helitrack.body_force(PARAMS, helitrack.ForceModel.paper, [0.0, 0.0], TRIM.inputs)
    with pytest.raises(ValueError, match=r"position_ned_m: expected shape \(3,\)"):
        helitrack.HoverTrajectory([0.0, 0.0])
    with pytest.raises(ValueError, match=r"array: expected shape \(12,\)"):
        helitrack.PlantState.from_array(np.zeros(13))
    with pytest.raises(ValueError, match="step_s must be positive"):
        helitrack.plant_step(PARAMS, np.zeros(12), TRIM.inputs, 0.0)
    with pytest.raises(ValueError, match="mass_kg"):
        bad = helitrack.HelicopterParameters()
        bad.mass_kg = -1.0
        helitrack.hover_trim(bad)
