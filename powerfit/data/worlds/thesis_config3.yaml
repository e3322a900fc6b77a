name: thesis_config3
description: Thesis obstacle configuration 3 (fig. 4.5, goal from table 4.1). Geometry approximated; the bin behind the bar is hidden from the start.
start: [0.0, 0.0, 0.0]
goals: [[1.5, 2.0]]
obstacles:
  - {type: wall, points: [[-0.5, -0.5], [2.7, -0.5], [2.7, 2.7], [-0.5, 2.7], [-0.5, -0.5]], thickness: 0.05, label: room}
  - {type: rect, center: [0.5, 0.9], size: [0.5, 0.15], yaw: 0.0, label: bar}
  - {type: circle, center: [1.05, 1.45], radius: 0.12, hidden: true, label: hidden bin}
