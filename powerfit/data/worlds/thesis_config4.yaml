name: thesis_config4
description: Thesis obstacle configuration 4 (fig. 4.6, goal from table 4.1). Geometry approximated; the bin behind the block is hidden from the start.
start: [0.0, 0.0, 0.0]
goals: [[2.0, 0.5]]
obstacles:
  - {type: wall, points: [[-0.5, -0.5], [2.7, -0.5], [2.7, 2.7], [-0.5, 2.7], [-0.5, -0.5]], thickness: 0.05, label: room}
  - {type: rect, center: [0.8, 0.2], size: [0.2, 0.4], yaw: 0.0, label: block}
  - {type: circle, center: [1.45, 0.4], radius: 0.12, hidden: true, label: hidden bin}
