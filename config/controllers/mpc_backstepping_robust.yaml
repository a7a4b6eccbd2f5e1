# The tuned controller (mpc_backstepping_tuned.yaml) retuned for robustness: the same architecture, beating the
# cascaded PID on both nominal scenarios, and without the tuned file's pitch limit cycle under model error
# (docs/robustness.md): outer tilt limit 0.4 rad instead of 0.5 (attitude commands the rotor tilt can follow),
# Q_xy position weight 30 and R_xy 22 instead of 20 and 17. Chosen by the sweep in docs/robustness.md.
# The tuned file's own notes follow.
# The paper's architecture (MPC outer loop + backstepping inner loop) tuned for the paper's helix and gust;
# chosen by the sweep in docs/comparison.md (tools/sweep_tuned.py). Differences from mpc_backstepping_paper.yaml:
# a faster outer loop (Q_xy position weight 20 instead of 5, R_xy 17 instead of 85; Q_z (300, 30), R_z 0.005),
# the input constraints inside the MPC (docs/constrained-mpc.md), offset-free tracking (docs/offset-free.md) and the
# eta_d_dot feed-forward in the inner loop. R_xy = 17 with the constraints is the centre of the region of the final
# sweep (docs/comparison.md) that beats the cascaded PID on both scenarios.
type: mpc_backstepping
outer:
  sample_time_s: 0.1                    # Delta t; 0.05 (horizons doubled) was no better (docs/comparison.md)
  height:
    cost_horizon: 5
    control_horizon: 3
    state_weight: [300.0, 30.0]
    input_weight: 0.005
  horizontal:
    cost_horizon: 10
    control_horizon: 6
    state_weight: [30.0, 15.0, 30.0, 15.0]
    input_weight: 22.0
  beyond_control_horizon: hold_last_move
  input_gain_source: current_measurement
  solver: scaled_gain
  tilt_max_rad: 0.4
  constrained: true                     # input constraints inside the QP (exact box-QP solver, warm-started)
  tilt_constraint: box                  # the circumscribed square: 0.485 m peak after the gust on xcell_full_wind
                                        # against 0.545 m with the exact disk (docs/constrained-mpc.md)
inner:
  sample_time_s: 0.005                  # 200 Hz, 20 inner steps per outer step
  k_eta: [18.0, 34.0, 28.0]             # alpha^2 I / 4: critically damped at alpha / 2 = 10 rad/s
  alpha: 20.0                           # 30 and 40 help on the paper plant but go unstable with the flapping lag
  feedforward_euler_rate: true          # extension: eta_d_dot feed-forward
  k_z: [0.0, 0.0, 0.0]                  # extension off: k_z = 5 destabilised every high-gain point of the sweep
offset_free: true                       # disturbance observer fed to the MPC as a known input (docs/offset-free.md)
disturbance_observer:
  bandwidth_radps: 1.0
  limit_mps2: 3.0
