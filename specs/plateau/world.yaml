# A dwell that pays off only after a plateau: staying in region a for four steps
# and then driving to b is shorter than ending in c, but needs three more steps.
workspace: {x: [0, 10000], y: [0, 10000]}
robot: {start: [1000, 1000], size: 200}
obstacles:
  - {name: wall, x: [4000, 6000], y: [0, 7000]}
regions:
  a: {x: [2000, 3000], y: [8000, 9000]}
  b: {x: [8000, 9000], y: [8000, 9000]}
  c: {x: [8000, 9000], y: [1000, 2000]}
