# Hover of the paper's X-Cell 60 with the paper's MPC + backstepping: the operating point of the margins of
# docs/margins.md. Run: build/bin/helitrack analyze config/analysis/hover_paper.yaml --bisect
name: hover_paper
duration_s: 20.0
vehicle: {file: ../vehicles/xcell60.yaml}
plant: {fidelity: paper, step_s: 0.001}
initial_state: {position_ned_m: [0.0, 0.0, -5.0]}
trajectory: {type: hover, point_ned_m: [0.0, 0.0, -5.0]}
wind: {gust: {enabled: false}}
controller: {file: ../controllers/mpc_backstepping_paper.yaml}
