name: open_room
description: Empty 4 m x 4 m room for teleoperation data collection (thesis section 3.5).
start: [0.0, 0.0, 0.0]
goals: []
obstacles:
  - {type: wall, points: [[-2.0, -2.0], [2.0, -2.0], [2.0, 2.0], [-2.0, 2.0], [-2.0, -2.0]], thickness: 0.05, label: room}
