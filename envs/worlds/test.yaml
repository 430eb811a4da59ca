# The test world (paper Figure 7b): other obstacles, exactly 11 dirt spots across the room.
name: test
size: 10.0
tile: 0.5
start: {x: 0.0, y: 0.0, yaw: random}
obstacles:
  - {shape: box, x: -2.0, y: 2.0, size: [1.4, 0.5], yaw: -0.4}
  - {shape: box, x: 3.0, y: 3.0, size: [0.7, 0.7], yaw: 0.8}
  - {shape: box, x: 2.0, y: -1.0, size: [0.4, 2.0], color: [0.55, 0.45, 0.7]}
  - {shape: cylinder, x: -3.0, y: -1.5, radius: 0.5}
  - {shape: cylinder, x: 0.5, y: 2.5, radius: 0.3}
  - {shape: cylinder, x: -1.0, y: -3.5, radius: 0.35, height: 0.8}
  - {shape: prism, x: 3.5, y: -3.5, side: 1.1, yaw: 0.2}
  - {shape: prism, x: -3.75, y: 3.75, side: 0.8, yaw: 1.0}
  - {shape: prism, x: -1.0, y: -0.75, side: 0.6}
dirt:
  - [1.25, 1.25]
  - [-1.75, 0.75]
  - [-4.25, 0.25]
  - [-2.75, 4.25]
  - [1.75, 4.25]
  - [4.25, 1.25]
  - [3.25, -1.75]
  - [1.25, -3.75]
  - [-2.25, -2.75]
  - [-4.25, -4.25]
  - [0.25, -1.75]
