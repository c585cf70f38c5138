robot: ur10e
part: {position: auto, holder_size: [0.05, 0.03]}
setups: auto
setup_search: {resting_poses: 4, turns: 2, max_setups: 2}
placement: {radius: [0.3, 0.6], azimuth: [-1, 1], radii: 3, azimuths: 5, refine_evaluations: 8}
home: [0, -1.5, 1.5, -1.5, -1.5, 0]
theta_r: 0.9
planner_checks: 5000
insertion_searches: 0
seed: 7
