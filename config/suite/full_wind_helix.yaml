# The paper's helix and gust on the high-fidelity plant: force model (9), rotor flapping, servos, fuselage drag.
name: full_wind_helix
duration_s: 40.0
vehicle: {file: ../vehicles/xcell60.yaml}
plant: {fidelity: full, step_s: 0.001, rotor_flapping: true, flapping_rate_coupling: true, servo_dynamics: true,
        fuselage_drag: true}
initial_state: {position_ned_m: [1.5, 0.0, -1.0], euler_rad: [0.0, 0.0, 0.5]}
trajectory: {type: helix, radius_m: 2.0, angular_rate_radps: 0.3333333333333333, climb_rate_mps: 1.0,
             center_ned_m: [0.0, 0.0, -1.0]}
wind: {gust: {enabled: true, velocity_ned_mps: [1.0, 1.0, 0.5], onset_s: 15.0}}
controller: {file: ../controllers/mpc_backstepping_paper.yaml}
