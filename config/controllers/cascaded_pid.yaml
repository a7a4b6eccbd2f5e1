# Baseline: a textbook cascaded PID as flown in PX4 / ArduPilot, tuned for the X-Cell 60 on both the paper's plant
# and the full plant with rotor flapping (docs/comparison.md explains the tuning and shows the sweep).
# Loop bandwidths: rate ~8 rad/s (below the flapping pole 1/tau_e = 10 rad/s), attitude 6, velocity 3, position 1.
type: cascaded_pid
sample_time_s: 0.01                 # every loop at 100 Hz
position_p: [1.0, 1.0, 1.0]         # [1/s]
velocity_p: [3.0, 3.0, 3.0]         # [1/s]
velocity_i: [1.0, 1.0, 1.0]         # [1/s^2]
velocity_d: [0.0, 0.0, 0.0]         # [-]
velocity_integral_limit_mps2: 3.0
max_speed_mps: 5.0
tilt_max_rad: 0.5
attitude_p: [6.0, 6.0, 4.0]         # [1/s]
rate_max_radps: [3.0, 3.0, 2.0]
rate_p: [8.0, 8.0, 15.0]            # [1/s]
rate_i: [0.0, 0.0, 0.0]             # [1/s^2]
rate_d: [0.0, 0.0, 0.0]             # [-]
# Rate feed-forward [1/s] = the rotor's flapping damping (c_m - z_m T) tau_e / I = 70.9 * 0.1 / (0.18, 0.34):
# 39.4 (roll), 20.9 (pitch); 0 in yaw (the tail rotor has no flapping lag).
rate_ff: [40.0, 20.0, 0.0]
