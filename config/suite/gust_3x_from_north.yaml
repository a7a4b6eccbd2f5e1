# The paper's helix with the gust_3x gust's strength, 4.5 m/s (|(3, 3, 1.5)|, 1.5 m/s down), from the north: air toward the south.
name: gust_3x_from_north
duration_s: 40.0
vehicle: {file: ../vehicles/xcell60.yaml}
plant: {fidelity: paper, step_s: 0.001}
initial_state: {position_ned_m: [1.5, 0.0, -1.0], euler_rad: [0.0, 0.0, 0.5]}
trajectory: {type: helix, radius_m: 2.0, angular_rate_radps: 0.3333333333333333, climb_rate_mps: 1.0,
             center_ned_m: [0.0, 0.0, -1.0]}
# By direction (docs/conventions.md, "Gust direction"): azimuth of the way the air moves, from north toward east;
# elevation -asin(1/3) below the horizontal, as gust_3x's (3, 3, 1.5) m/s.
wind: {gust: {enabled: true, speed_mps: 4.5, azimuth_rad: 3.141592653589793, elevation_rad: -0.3398369094541219, onset_s: 15.0}}
controller: {file: ../controllers/mpc_backstepping_paper.yaml}
