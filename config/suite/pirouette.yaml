# A pirouette: 0.5 m/s north while yawing at 1 rad/s (through +-pi every 6.3 s).
name: pirouette
duration_s: 30.0
vehicle: {file: ../vehicles/xcell60.yaml}
plant: {fidelity: paper, step_s: 0.001}
initial_state: {position_ned_m: [0.0, 0.0, -2.0]}
trajectory: {type: pirouette, start_ned_m: [0.0, 0.0, -2.0], velocity_ned_mps: [0.5, 0.0, 0.0], yaw_rate_radps: 1.0}
wind: {gust: {enabled: false}}
controller: {file: ../controllers/mpc_backstepping_paper.yaml}
