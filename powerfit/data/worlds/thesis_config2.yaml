name: thesis_config2
description: Thesis obstacle configuration 2 (fig. 4.4, goal from table 4.1). Geometry approximated; the bin behind the drum is hidden from the start.
start: [0.0, 0.0, 0.0]
goals: [[1.8, 1.8]]
obstacles:
  - {type: wall, points: [[-0.5, -0.5], [2.7, -0.5], [2.7, 2.7], [-0.5, 2.7], [-0.5, -0.5]], thickness: 0.05, label: room}
  - {type: circle, center: [0.6, 0.6], radius: 0.15, label: drum}
  - {type: circle, center: [1.2, 1.15], radius: 0.12, hidden: true, label: hidden bin}
  - {type: rect, center: [1.7, 0.6], size: [0.3, 0.2], yaw: 0.3, label: side box}
