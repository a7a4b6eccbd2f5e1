# The helicopter a user flies and has no numbers for: the X-Cell 60 of config/vehicles/xcell60.yaml with its mass,
# inertias, hub stiffness and rotor torque coefficient moved by 15-35 % (geometry kept: hub positions are measured
# with a tape). The identification examples fly this as the world and identify it starting from the X-Cell file;
# docs/identification.md compares the identified numbers with these.
mass_kg: 9.43                               # x 1.15
gravity_mps2: 9.81
inertia_diag_kgm2: [0.234, 0.255, 0.378]    # x 1.30, 0.75, 1.35
main_rotor_hub_m: [0.0, 0.0, -0.235]
tail_rotor_hub_m: [-0.91, 0.0, -0.08]
hub_stiffness_nm_per_rad: 35.1              # x 0.675
rotor_torque_coeff_m_per_sqrt_n: 0.0053424  # x 1.20
rotor_torque_offset_nm: 0.6304
limits:
  thrust_main_max_n: 201.105
  tilt_max_rad: 0.17
  thrust_tail_max_n: 27.0
