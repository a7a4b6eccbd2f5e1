# An inspection orbit (r 4 m, 0.3 rad/s) with the nose on the centre: the yaw reference grows by 2 pi every 21 s.
name: orbit
duration_s: 40.0
vehicle: {file: ../vehicles/xcell60.yaml}
plant: {fidelity: paper, step_s: 0.001}
initial_state: {position_ned_m: [4.0, 0.0, -2.0], euler_rad: [0.0, 0.0, 3.141592653589793]}
trajectory: {type: orbit, center_ned_m: [0.0, 0.0, -2.0], radius_m: 4.0, angular_rate_radps: 0.3}
wind: {gust: {enabled: false}}
controller: {file: ../controllers/mpc_backstepping_paper.yaml}
