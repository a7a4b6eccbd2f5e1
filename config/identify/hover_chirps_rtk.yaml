# Identification flight: hover of an unknown helicopter (unknown_vehicle.yaml, the world, with a 15 ms actuator
# delay) under the tuned MPC + backstepping designed on the X-Cell file (all its user has), on estimated state (rtk
# sensors, EKF), one logarithmic chirp per actuator channel after the other (ArduPilot SYSID's shape: a hold at the
# start frequency, fade-in, sweep, fade-out), injected at the actuator commands at the controller's rate.
# Run: build/bin/helitrack run config/identify/hover_chirps_rtk.yaml --sensor-log --out results/identify_chirps
# then: build/bin/helitrack identify results/identify_chirps/sensor_log --vehicle config/vehicles/xcell60.yaml
name: hover_chirps_rtk
duration_s: 120.0
vehicle: {file: unknown_vehicle.yaml}
design_vehicle: {file: ../vehicles/xcell60.yaml}
plant: {fidelity: paper, step_s: 0.001, actuator_delay_s: 0.015}
initial_state: {position_ned_m: [0.0, 0.0, -5.0]}
trajectory: {type: hover, point_ned_m: [0.0, 0.0, -5.0]}
wind: {gust: {enabled: false}}
controller: {file: ../controllers/mpc_backstepping_tuned.yaml}
sensors: {profile: rtk, seed: 1}
estimator: {type: ekf}
excitation:
  - {point: actuator.tilt_lat_rad, type: log_chirp, magnitude: 0.015, start_frequency_hz: 0.3, stop_frequency_hz: 12.0,
     hold_s: 3.3333333333333335, sweep_s: 22.0, fade_in_s: 2.0, fade_out_s: 1.0, start_time_s: 3.0}
  - {point: actuator.tilt_lon_rad, type: log_chirp, magnitude: 0.015, start_frequency_hz: 0.3, stop_frequency_hz: 12.0,
     hold_s: 3.3333333333333335, sweep_s: 22.0, fade_in_s: 2.0, fade_out_s: 1.0, start_time_s: 31.0}
  - {point: actuator.thrust_tail_n, type: log_chirp, magnitude: 1.5, start_frequency_hz: 0.3, stop_frequency_hz: 12.0,
     hold_s: 3.3333333333333335, sweep_s: 22.0, fade_in_s: 2.0, fade_out_s: 1.0, start_time_s: 59.0}
  - {point: actuator.thrust_main_n, type: log_chirp, magnitude: 8.0, start_frequency_hz: 0.3, stop_frequency_hz: 12.0,
     hold_s: 3.3333333333333335, sweep_s: 22.0, fade_in_s: 2.0, fade_out_s: 1.0, start_time_s: 87.0}
