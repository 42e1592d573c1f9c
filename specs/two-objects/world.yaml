# Three walls between the objects and their drop-off points.
workspace: {x: [0, 8000], y: [0, 6000]}
robot: {start: [500, 5500], heading: 0, size: 400}
objects:
  - {id: 1, position: [3500, 1500]}
  - {id: 2, position: [7500, 2500]}
obstacles:
  - {name: west-wall, x: [2000, 2300], y: [0, 4000]}
  - {name: middle-wall, x: [4500, 4800], y: [2000, 6000]}
  - {name: east-wall, x: [6000, 6300], y: [0, 3500]}
