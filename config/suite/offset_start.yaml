# The paper's helix (no gust) from a start 10 m off the path, at rest: the approach and its overshoot.
name: offset_start
duration_s: 40.0
vehicle: {file: ../vehicles/xcell60.yaml}
plant: {fidelity: paper, step_s: 0.001}
initial_state: {position_ned_m: [12.0, 0.0, -1.0]}
trajectory: {type: helix, radius_m: 2.0, angular_rate_radps: 0.3333333333333333, climb_rate_mps: 1.0,
             center_ned_m: [0.0, 0.0, -1.0]}
wind: {gust: {enabled: false}}
controller: {file: ../controllers/mpc_backstepping_paper.yaml}
