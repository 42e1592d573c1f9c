# The slides' probabilistic mission made concrete: a wall across the floor with three doors and a gap.
# The straight way to the object goes through door1 (open 20 % of the time), longer ones through door2 or
# door3 (80 % each), and the longest round the wall's north end, through no door.
workspace: {x: [0, 10000], y: [0, 10000]}
robot:
  start: [1000, 2000]
  size: 400                                  # clearance 200
  speed: {min: 2000, nominal: 5000, max: 7000, distribution: uniform}   # mm per second: 2 to 7 m/s
objects:
  - {id: 1, position: [9000, 2000], approach: [0]}
locations: {dock: [1000, 3000]}
deadline: 18                                 # seconds for the whole mission
obstacles:                                   # the wall x in [4900, 5100], open at the doors and above y = 9000
  - {name: wall_south, x: [4900, 5100], y: [0, 1500]}
  - {name: wall_mid, x: [4900, 5100], y: [2500, 4500]}
  - {name: wall_high, x: [4900, 5100], y: [5500, 6500]}
  - {name: wall_north, x: [4900, 5100], y: [7500, 9000]}
doors:
  - {name: door1, x: [4900, 5100], y: [1500, 2500], p_open: 0.2}
  - {name: door2, x: [4900, 5100], y: [4500, 5500], p_open: 0.8}
  - {name: door3, x: [4900, 5100], y: [6500, 7500], p_open: 0.8}
