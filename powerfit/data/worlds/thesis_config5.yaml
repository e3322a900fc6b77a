name: thesis_config5
description: Thesis obstacle configuration 5 (fig. 4.7, goal from table 4.1). Geometry approximated; the bin behind the L-shaped screen is hidden from the start.
start: [0.0, 0.0, 0.0]
goals: [[2.0, 2.0]]
obstacles:
  - {type: wall, points: [[-0.5, -0.5], [2.7, -0.5], [2.7, 2.7], [-0.5, 2.7], [-0.5, -0.5]], thickness: 0.05, label: room}
  - {type: polygon, points: [[0.6, 0.95], [1.0, 0.95], [1.0, 0.55], [0.9, 0.55], [0.9, 0.85], [0.6, 0.85]], label: L screen}
  - {type: circle, center: [1.5, 1.45], radius: 0.12, hidden: true, label: hidden bin}
