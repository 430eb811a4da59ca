# The static training layout (paper Figure 7a): a 10 x 10 m room, mixed shapes, 18 dirt spots.
name: train
size: 10.0
tile: 0.5
start: {x: 0.0, y: 0.0, yaw: random}
obstacles:
  - {shape: box, x: 2.5, y: 2.0, size: [1.2, 0.6], yaw: 0.3}
  - {shape: box, x: -3.0, y: -2.5, size: [0.8, 0.8]}
  - {shape: box, x: 0.5, y: -1.75, size: [0.5, 1.5], color: [0.55, 0.45, 0.7]}
  - {shape: cylinder, x: -2.5, y: 2.5, radius: 0.4}
  - {shape: cylinder, x: 3.0, y: -2.0, radius: 0.3}
  - {shape: cylinder, x: 0.0, y: 3.5, radius: 0.35, height: 0.8}
  - {shape: prism, x: -3.5, y: 0.5, side: 0.9, yaw: 0.5}
  - {shape: prism, x: 1.75, y: -3.75, side: 1.0}
dirt:
  - [1.25, 0.75]
  - [-1.25, 1.25]
  - [-0.75, -1.25]
  - [2.25, -0.75]
  - [3.75, 0.75]
  - [4.25, 3.75]
  - [1.25, 3.25]
  - [-1.25, 4.25]
  - [-3.75, 3.75]
  - [-4.25, 1.75]
  - [-2.25, -0.25]
  - [-4.25, -3.75]
  - [-1.75, -3.75]
  - [0.25, -4.25]
  - [3.75, -3.25]
  - [4.25, -1.25]
  - [2.25, 1.25]
  - [-0.25, 2.25]
