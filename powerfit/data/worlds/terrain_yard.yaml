name: terrain_yard
description: >-
  A fenced 24 m x 16 m winter yard for a Husky: snow everywhere but on an asphalt drive along its
  south and east sides, with a sandy patch and an iced pond in the snow and three crates. From the
  south-west corner to the north-east one the straight way is 24 m of snow; the drive is 34 m on
  asphalt (at 1 m/s the Husky's description prices snow at 284 J/m and asphalt at 135 J/m).
start: [1.5, 1.2, 0.0]
goals: [[22.5, 14.5], [12.0, 14.0], [22.5, 1.2]]
obstacles:
  - {type: wall, points: [[0.0, 0.0], [24.0, 0.0], [24.0, 16.0], [0.0, 16.0], [0.0, 0.0]], thickness: 0.1, label: fence}
  - {type: rect, center: [9.0, 8.0], size: [1.2, 1.2], label: crate}
  - {type: rect, center: [15.0, 5.5], size: [1.2, 1.2], label: crate}
  - {type: rect, center: [6.0, 12.5], size: [1.2, 1.2], label: crate}
terrain:
  default: snow
  regions:
    - {class: asphalt, polygon: [[0.0, 0.0], [24.0, 0.0], [24.0, 2.6], [0.0, 2.6]]}
    - {class: asphalt, polygon: [[21.4, 0.0], [24.0, 0.0], [24.0, 16.0], [21.4, 16.0]]}
    - {class: sandy_loam, polygon: [[3.0, 5.0], [7.0, 5.0], [7.0, 9.0], [3.0, 9.0]]}
    - {class: ice, polygon: [[13.0, 9.0], [18.0, 9.0], [18.0, 13.0], [13.0, 13.0]]}
