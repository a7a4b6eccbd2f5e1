# Identification flight with every axis excited at once: the unknown helicopter of hover_chirps_rtk.yaml at hover,
# a Schroeder-phased multisine on each actuator channel, the harmonics of a 20 s period from 0.3 to 8 Hz dealt out
# over the four channels (every fourth harmonic to each: disjoint frequencies), 60 s of excitation.
# Run: build/bin/helitrack run config/identify/hover_multisine_rtk.yaml --sensor-log --out results/identify_multisine
name: hover_multisine_rtk
duration_s: 66.0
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
  - {point: actuator.tilt_lat_rad, type: multisine, magnitude: 0.015, low_frequency_hz: 0.3, high_frequency_hz: 8.0,
     period_s: 20.0, axis_index: 0, axis_count: 4, duration_s: 60.0, fade_in_s: 2.0, fade_out_s: 2.0, start_time_s: 3.0}
  - {point: actuator.tilt_lon_rad, type: multisine, magnitude: 0.015, low_frequency_hz: 0.3, high_frequency_hz: 8.0,
     period_s: 20.0, axis_index: 1, axis_count: 4, duration_s: 60.0, fade_in_s: 2.0, fade_out_s: 2.0, start_time_s: 3.0}
  - {point: actuator.thrust_tail_n, type: multisine, magnitude: 1.5, low_frequency_hz: 0.3, high_frequency_hz: 8.0,
     period_s: 20.0, axis_index: 2, axis_count: 4, duration_s: 60.0, fade_in_s: 2.0, fade_out_s: 2.0, start_time_s: 3.0}
  - {point: actuator.thrust_main_n, type: multisine, magnitude: 8.0, low_frequency_hz: 0.3, high_frequency_hz: 8.0,
     period_s: 20.0, axis_index: 3, axis_count: 4, duration_s: 60.0, fade_in_s: 2.0, fade_out_s: 2.0, start_time_s: 3.0}
