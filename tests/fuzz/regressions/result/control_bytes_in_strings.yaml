abical_result: 1
output_unit: "m\rA\t\x01"
parameters:
  bias_x: {value: 0, sigma: 0}
warnings: ["line\r\nbreak"]
