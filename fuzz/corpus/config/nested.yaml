train:
  steps: 100
  seed: 3
loss:
  bse: 0.5
field: {levels: 8, features: 4}
render:
  anneal_end: 500
