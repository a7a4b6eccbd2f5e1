"""State estimators step by step from Python: the error-state EKF fed by hand at rest converges onto the truth with
a covariance that says so, bad arrays and settings are refused by name, and a scenario's own filter settings."""
import numpy as np
import pytest

import helitrack
from conftest import CONFIG_DIR

G = 9.81
FIELD_NED = np.array([2.5e-5, 0.0, 4.33e-5])  # the filter's default Earth field [T]


def feed_at_rest(ekf, position, seconds, imu_hz=200.0, gnss_hz=10.0, gnss_offset=None):
    """A vehicle level and at rest, nose north: exact IMU, magnetometer, baro and GNSS samples."""
    steps = int(round(seconds * imu_hz))
    gnss_every = int(round(imu_hz / gnss_hz))
    for k in range(1, steps + 1):
        t = k / imu_hz
        ekf.feed_imu(helitrack.ImuSample(t, np.zeros(3), np.array([0.0, 0.0, -G])))
        if k % gnss_every == 0:
            p = position if gnss_offset is None else position + gnss_offset
            ekf.feed_gnss(helitrack.GnssSample(t, p, np.zeros(3)))
            ekf.feed_magnetometer(helitrack.MagnetometerSample(t, FIELD_NED))
            ekf.feed_baro(helitrack.BaroSample(t, -position[2]))
    return ekf.output()


def test_ekf_at_rest_aligns_and_converges_onto_the_truth():
    ekf = helitrack.ErrorStateEkf()
    position = np.array([1.0, 2.0, -3.0])
    first = feed_at_rest(ekf, position, 1.0)
    assert first.status == helitrack.EstimatorStatus.aligning
    assert not helitrack.is_usable(first.status)
    out = feed_at_rest(ekf, position, 6.0)
    assert out.status == helitrack.EstimatorStatus.ok
    assert helitrack.is_usable(out.status)
    error = out.measurement.position_ned_m - position
    # Within three of its own sigmas, and the sigmas below the GNSS's (8.5 mm horizontal, 14.8 mm vertical).
    assert np.all(np.abs(error) < 3.0 * out.position_sigma_m + 1e-6), (error, out.position_sigma_m)
    assert np.all(out.position_sigma_m < np.array([0.0085, 0.0085, 0.0148]))
    assert np.allclose(out.measurement.euler_rad, 0.0, atol=1e-3)
    assert np.allclose(out.measurement.velocity_ned_mps, 0.0, atol=1e-2)
    assert ekf.counters.gnss_position_fused > 20
    assert ekf.counters.gnss_position_rejected == 0


def test_ekf_gates_a_jump_in_the_gnss_and_counts_it():
    ekf = helitrack.ErrorStateEkf()
    position = np.array([0.0, 0.0, -2.0])
    feed_at_rest(ekf, position, 4.0)
    before = ekf.output().measurement.position_ned_m.copy()
    feed_at_rest(ekf, position, 0.5, gnss_offset=np.array([5.0, 0.0, 0.0]))  # 5 m: hundreds of sigmas
    assert ekf.counters.gnss_position_rejected > 0
    assert np.allclose(ekf.output().measurement.position_ned_m, before, atol=0.05)


def test_a_clipped_sample_is_counted_and_widens_the_velocity_sigma():
    ekf = helitrack.ErrorStateEkf()
    position = np.array([0.0, 0.0, -2.0])
    feed_at_rest(ekf, position, 4.0)
    assert ekf.counters.imu_clipped == 0
    sigma_before = ekf.output().velocity_sigma_mps.copy()
    clipped = helitrack.ImuSample(4.005, np.zeros(3), np.array([0.0, 0.0, -G]))
    clipped.accel_clipped = [True, False, False]  # body x at full scale (level, nose north: north)
    assert list(clipped.accel_clipped) == [True, False, False]
    ekf.feed_imu(clipped)
    for k in range(2, 40):  # past the fusion horizon, without GNSS, so the widened step reaches the covariance
        ekf.feed_imu(helitrack.ImuSample(4.0 + 0.005 * k, np.zeros(3), np.array([0.0, 0.0, -G])))
    assert ekf.counters.imu_clipped == 1
    sigma_after = ekf.output().velocity_sigma_mps
    # sigma_clip dt = 16 g x 5 ms = 0.78 m/s on north, twice (both steps that use the sample); east and down unchanged
    assert sigma_after[0] > 0.5, sigma_after
    assert np.all(sigma_after[1:] < 2.0 * sigma_before[1:] + 1e-3), (sigma_before, sigma_after)


def test_bad_arrays_and_settings_are_refused_by_name():
    with pytest.raises(ValueError, match="gyro_radps: expected shape \\(3,\\)"):
        helitrack.ImuSample(0.0, [1.0, 2.0], [0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="position_ned_m"):
        helitrack.GnssSample(0.0, "north", np.zeros(3))
    settings = helitrack.ErrorStateEkfSettings()
    settings.fusion_horizon_s = -1.0
    with pytest.raises(helitrack.ConfigError, match="estimator.fusion_horizon_s"):
        helitrack.ErrorStateEkf(settings)


def test_a_scenarios_filter_knows_its_sensors():
    rtk = helitrack.load_scenario(str(CONFIG_DIR / "paper_helix_rtk.yaml")).estimator_settings()
    standard = helitrack.load_scenario(str(CONFIG_DIR / "paper_helix_standard.yaml")).estimator_settings()
    assert np.all(standard.gnss_position_sigma_m > 10.0 * rtk.gnss_position_sigma_m)
    ekf = helitrack.ErrorStateEkf(rtk)
    assert ekf.output().status == helitrack.EstimatorStatus.aligning
    # The paper's scenario flies the perfect estimator: no filter settings.
    assert helitrack.load_scenario(str(CONFIG_DIR / "paper_helix.yaml")).estimator_settings() is None


def test_the_filter_aligns_only_on_a_fix_that_passes_its_preflight_checks():
    settings = helitrack.ErrorStateEkfSettings()
    settings.gnss_alignment_min_fix = helitrack.GnssFixType.rtk_fixed
    ekf = helitrack.ErrorStateEkf(settings)
    position = np.array([0.0, 0.0, -2.0])
    # GnssSample's fix defaults to a 3-D one: below the RTK fix required, so the filter keeps aligning.
    assert helitrack.GnssSample().fix_type == helitrack.GnssFixType.three_d
    assert feed_at_rest(ekf, position, 4.0).status == helitrack.EstimatorStatus.aligning
    sample = helitrack.GnssSample(4.05, position, np.zeros(3))
    sample.fix_type = helitrack.GnssFixType.rtk_fixed
    sample.horizontal_accuracy_m = 0.01
    ekf.feed_gnss(sample)
    for k in range(1, 20):
        ekf.feed_imu(helitrack.ImuSample(4.0 + 0.005 * k, np.zeros(3), np.array([0.0, 0.0, -G])))
    assert ekf.output().status == helitrack.EstimatorStatus.ok


def test_past_its_dead_reckoning_limit_the_position_is_invalid_until_gnss_returns():
    settings = helitrack.ErrorStateEkfSettings()
    assert settings.dead_reckoning_limit_s == float("inf")  # the default: no limit
    settings.dead_reckoning_limit_s = 0.0
    with pytest.raises(helitrack.ConfigError, match="estimator.dead_reckoning_limit_s"):
        helitrack.ErrorStateEkf(settings)
    settings.dead_reckoning_limit_s = 2.0
    ekf = helitrack.ErrorStateEkf(settings)
    position = np.array([0.0, 0.0, -2.0])
    assert feed_at_rest(ekf, position, 5.0).position_valid
    t0 = ekf.output().measurement.time_s
    for k in range(1, 3 * 200 + 1):  # 3 s of IMU alone, at rest
        ekf.feed_imu(helitrack.ImuSample(t0 + k / 200.0, np.zeros(3), np.array([0.0, 0.0, -G])))
    out = ekf.output()
    assert out.status == helitrack.EstimatorStatus.dead_reckoning
    assert not out.position_valid
    t1 = out.measurement.time_s
    for k in range(1, 200 + 1):  # GNSS again
        t = t1 + k / 200.0
        ekf.feed_imu(helitrack.ImuSample(t, np.zeros(3), np.array([0.0, 0.0, -G])))
        if k % 20 == 0:
            ekf.feed_gnss(helitrack.GnssSample(t, position, np.zeros(3)))
    assert ekf.output().position_valid
