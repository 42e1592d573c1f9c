workspace: {x: [-5000, 5000], y: [-2000, 4000]}
robot:
  start: [-4000, -2000]   # x, y
  heading: 0              # degrees, default 0
  home: [-4000, -2000]    # default: start
  size: 600               # side of the square footprint (the slides' a.l); clearance is size/2
objects:
  - {id: 1, position: [4000, -1000], approach: [0]}  # headings in degrees the robot may face the object from; default [0, 90, 180, 270]
obstacles:
  - {name: wall, x: [-5000, 2950], y: [650, 3150]}   # axis-aligned rectangles
locations: {dock: [-4000, 4000]}                     # named points
regions: {zone: {x: [0, 1000], y: [0, 1000]}}        # named rectangles
