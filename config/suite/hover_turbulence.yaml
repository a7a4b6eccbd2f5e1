# Hover in moderate Dryden turbulence (seeded) on the high-fidelity plant, the wind acting through fuselage drag.
name: hover_turbulence
duration_s: 40.0
vehicle: {file: ../vehicles/xcell60.yaml}
plant: {fidelity: full, step_s: 0.001, rotor_flapping: true, flapping_rate_coupling: true, servo_dynamics: true,
        fuselage_drag: true}
initial_state: {position_ned_m: [0.0, 0.0, -5.0]}
trajectory: {type: hover, point_ned_m: [0.0, 0.0, -5.0]}
wind: {gust: {enabled: false}, turbulence: {severity: moderate, entry: drag, seed: 1}}
controller: {file: ../controllers/mpc_backstepping_paper.yaml}
