# Validation flight for identification (docs/identification.md): the unknown helicopter of hover_chirps_rtk.yaml at
# hover, a 3-2-1-1 on each actuator channel after the other, the other sensors' seed. Not used by the fit: the
# identified model is driven by these logged commands and its outputs compared with the logged ones (Theil's
# inequality coefficient). Run: build/bin/helitrack run config/identify/hover_doublets_rtk.yaml --sensor-log
#   --out results/identify_doublets
name: hover_doublets_rtk
duration_s: 44.0
vehicle: {file: unknown_vehicle.yaml}
design_vehicle: {file: ../vehicles/xcell60.yaml}
plant: {fidelity: paper, step_s: 0.001, actuator_delay_s: 0.015}
initial_state: {position_ned_m: [0.0, 0.0, -5.0]}
trajectory: {type: hover, point_ned_m: [0.0, 0.0, -5.0]}
wind: {gust: {enabled: false}}
controller: {file: ../controllers/mpc_backstepping_tuned.yaml}
sensors: {profile: rtk, seed: 101}
estimator: {type: ekf}
excitation:
  - {point: actuator.tilt_lat_rad, type: '3211', magnitude: 0.02, pulse_s: 0.5, start_time_s: 4.0}
  - {point: actuator.tilt_lon_rad, type: '3211', magnitude: 0.02, pulse_s: 0.5, start_time_s: 14.0}
  - {point: actuator.thrust_tail_n, type: '3211', magnitude: 1.5, pulse_s: 0.5, start_time_s: 24.0}
  - {point: actuator.thrust_main_n, type: '3211', magnitude: 8.0, pulse_s: 0.5, start_time_s: 34.0}
