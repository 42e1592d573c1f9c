# Two robots swap ends of a corridor one robot wide, with a single passing bay half-way.
workspace: {x: [0, 6000], y: [0, 1400]}
robots:
  - {id: r1, start: [500, 500], size: 400}
  - {id: r2, start: [5500, 500], size: 400}
obstacles:
  - {name: floor, x: [0, 6000], y: [0, 250]}
  - {name: west_wall, x: [0, 2700], y: [750, 1400]}
  - {name: east_wall, x: [3300, 6000], y: [750, 1400]}
locations: {west: [500, 500], east: [5500, 500]}
