# A wider, faster helix (r 5 m, 0.7 rad/s, climb 2 m/s: 3.5 m/s and 2.45 m/s^2, a 0.245 rad thrust tilt) with the gust.
name: fast_helix
duration_s: 40.0
vehicle: {file: ../vehicles/xcell60.yaml}
plant: {fidelity: paper, step_s: 0.001}
initial_state: {position_ned_m: [5.0, 0.0, -1.0]}
trajectory: {type: helix, radius_m: 5.0, angular_rate_radps: 0.7, climb_rate_mps: 2.0, center_ned_m: [0.0, 0.0, -1.0]}
wind: {gust: {enabled: true, velocity_ned_mps: [1.0, 1.0, 0.5], onset_s: 15.0}}
controller: {file: ../controllers/mpc_backstepping_paper.yaml}
