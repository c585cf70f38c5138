part: {position: [0.3, 0.1, 0.05], rpy: [1.5707963267948966, 0, 0], holder: false}
setups:
  - {rpy: [0, 0, 0]}
  - {rpy: [3.141592653589793, 0, 0], offset: [0, 0, 0.01], name: upside down}
free_roll: false
rotation_steps: 6
order_by_joint_time: false
