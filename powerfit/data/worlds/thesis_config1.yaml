name: thesis_config1
description: Thesis obstacle configuration 1 (fig. 4.3, goal from table 4.1). Geometry approximated; the block behind the diamond is hidden from the start.
start: [0.0, 0.0, 0.0]
goals: [[1.8, 1.8]]
obstacles:
  - {type: wall, points: [[-0.5, -0.5], [2.7, -0.5], [2.7, 2.7], [-0.5, 2.7], [-0.5, -0.5]], thickness: 0.05, label: room}
  - {type: rect, center: [0.75, 0.75], size: [0.3, 0.3], yaw: 0.7854, label: box}
  - {type: rect, center: [1.35, 1.35], size: [0.25, 0.25], yaw: 0.0, hidden: true, label: hidden box}
