abical_result: 1
model: "a: b"
parameters:
  bias_x: {value: 0, sigma: 0}
