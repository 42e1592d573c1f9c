workspace: {x: [-5000, 5000], y: [-2000, 4000]}
robots:                   # a fleet of one, as a script that writes fleets writes it
  - {id: r1, start: [-4000, -2000], heading: 0, home: [-4000, -2000], size: 600}
objects:
  - {id: 1, position: [4000, -1000], approach: [0]}  # headings in degrees the robot may face the object from; default [0, 90, 180, 270]
obstacles:
  - {name: wall, x: [-5000, 2950], y: [650, 3150]}   # axis-aligned rectangles
locations: {dock: [-4000, 4000]}                     # named points
regions: {zone: {x: [0, 1000], y: [0, 1000]}}        # named rectangles
