# The robot's body, keep-out regions and a box in the way (README, "Keep-out regions and the robot's body").
workspace: {x: [0, 6000], y: [0, 4000], walls: true}   # the whole 600 footprint stays inside
robot: {start: [500, 500], size: 600, margin: 50}        # 50 more room from the shelf and the walls
objects:
  - {id: 1, position: [3000, 2000], size: 400, blocks: true}   # a box on the floor, in the way until moved
obstacles:
  - {name: shelf, x: [1500, 2000], y: [0, 2600]}
regions:
  wet_floor: {x: [4000, 5000], y: [0, 1500], keep_out: true}   # an obstacle for the footprint
  lab: {x: [5200, 6000], y: [0, 800]}
