# The paper's helix with a gust three times the paper's: (3, 3, 1.5) m/s from 15 s.
name: gust_3x
duration_s: 40.0
vehicle: {file: ../vehicles/xcell60.yaml}
plant: {fidelity: paper, step_s: 0.001}
initial_state: {position_ned_m: [1.5, 0.0, -1.0], euler_rad: [0.0, 0.0, 0.5]}
trajectory: {type: helix, radius_m: 2.0, angular_rate_radps: 0.3333333333333333, climb_rate_mps: 1.0,
             center_ned_m: [0.0, 0.0, -1.0]}
wind: {gust: {enabled: true, velocity_ned_mps: [3.0, 3.0, 1.5], onset_s: 15.0}}
controller: {file: ../controllers/mpc_backstepping_paper.yaml}
