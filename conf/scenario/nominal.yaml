# Section 6.1: the plant is exactly the model, the initial state is repeated exactly.
name: nominal
delta: [0.0]     # rad, every joint (or one entry per joint)
