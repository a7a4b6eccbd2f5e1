# Baseline: a textbook cascaded PID as flown in PX4 / ArduPilot (docs/comparison.md explains the tuning).
# Loop bandwidths separate by about 3x: rate 30, attitude 8, velocity 3, position 1 [rad/s].
type: cascaded_pid
sample_time_s: 0.01                 # every loop at 100 Hz, like the backstepping loop
position_p: [1.0, 1.0, 1.0]         # [1/s]
velocity_p: [3.0, 3.0, 3.0]         # [1/s]
velocity_i: [1.0, 1.0, 1.0]         # [1/s^2]
velocity_d: [0.0, 0.0, 0.0]         # [-]
velocity_integral_limit_mps2: 3.0
max_speed_mps: 5.0
tilt_max_rad: 0.5
attitude_p: [8.0, 8.0, 4.0]         # [1/s]
rate_max_radps: [3.0, 3.0, 2.0]
rate_p: [30.0, 30.0, 15.0]          # [1/s]
rate_i: [0.0, 0.0, 0.0]             # [1/s^2]
rate_d: [0.0, 0.0, 0.0]             # [-]
