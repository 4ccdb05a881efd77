# Section 6.1: the plant is exactly the model, the initial state is repeated exactly.
name: nominal
delta: [0.0, 0.0]
