robot: ur5e
base: {xyz: [0.1, 0, 0], rpy: [0, 0, 0.5]}
obstacles:
  - {name: table, box: [1.2, 1.2, 0.05], xyz: [0, 0, -0.025]}
  - {name: post, cylinder: {radius: 0.05, length: 0.3}, xyz: [0.3, -0.3, 0.15], rpy: [0, 0.1, 0]}
tool: {length: 0.12, radius: 0.008}
dwell_s: 0
speed_scale: 0.5
blend_rad: 0.02
