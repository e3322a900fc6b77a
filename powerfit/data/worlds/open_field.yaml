name: open_field
description: Empty 40 m x 40 m yard for teleoperating a larger robot (a Husky at 1 m/s drives its arcs, weaves and U-turns at speed for half a minute between the walls).
start: [0.0, 0.0, 0.0]
goals: []
obstacles:
  - {type: wall, points: [[-20.0, -20.0], [20.0, -20.0], [20.0, 20.0], [-20.0, 20.0], [-20.0, -20.0]], thickness: 0.1, label: yard}
