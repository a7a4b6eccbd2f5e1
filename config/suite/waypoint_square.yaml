# A 10 m square route with 90-degree corners (minimum snap, 2 m/s cruise, 1 m/s^2), nose along the velocity.
name: waypoint_square
duration_s: 40.0
vehicle: {file: ../vehicles/xcell60.yaml}
plant: {fidelity: paper, step_s: 0.001}
initial_state: {position_ned_m: [0.0, 0.0, -2.0]}
trajectory: {type: waypoints, cruise_speed_mps: 2.0, acceleration_mps2: 1.0,
             waypoints_ned_m: [[0, 0, -2], [10, 0, -2], [10, 10, -2], [0, 10, -2], [0, 0, -2]],
             yaw: {mode: along_velocity}}
wind: {gust: {enabled: false}}
controller: {file: ../controllers/mpc_backstepping_paper.yaml}
