# A figure eight (Gerono, 8 m long, 16 s a lap) with the nose along the velocity: yaw swings through +-pi each lap.
name: lemniscate
duration_s: 40.0
vehicle: {file: ../vehicles/xcell60.yaml}
plant: {fidelity: paper, step_s: 0.001}
initial_state: {position_ned_m: [0.0, 0.0, -2.0], euler_rad: [0.0, 0.0, 0.7853981633974483]}
trajectory: {type: lemniscate, size_m: 4.0, period_s: 16.0, center_ned_m: [0.0, 0.0, -2.0],
             yaw: {mode: along_velocity}}
wind: {gust: {enabled: false}}
controller: {file: ../controllers/mpc_backstepping_paper.yaml}
