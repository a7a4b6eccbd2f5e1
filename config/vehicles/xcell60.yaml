# MIT X-Cell 60, as used in Section V of the paper (parameters from Gavrilets, Mettler and Feron, 2001).
# Units are in the key names; body frame x forward, y right, z down.
mass_kg: 8.2
gravity_mps2: 9.81
inertia_diag_kgm2: [0.18, 0.34, 0.28]       # I = diag(Ixx, Iyy, Izz)
main_rotor_hub_m: [0.0, 0.0, -0.235]        # h_M = (x_m, y_m, z_m)
tail_rotor_hub_m: [-0.91, 0.0, -0.08]       # h_T = (x_t, y_t, z_t)
hub_stiffness_nm_per_rad: 52.0              # c_m, eq (12)
rotor_torque_coeff_m_per_sqrt_n: 0.004452   # C^M in Q_M = C^M T_M^1.5 + D^M
rotor_torque_offset_nm: 0.6304              # D^M
limits:                                     # not in the paper: Gavrilets' X-Cell data
  thrust_main_max_n: 201.105                # about 2.5 m g
  tilt_max_rad: 0.17                        # |a|, |b|: validity of the linear rotor-force model (~10 deg)
  thrust_tail_max_n: 27.0                   # |T_T|
