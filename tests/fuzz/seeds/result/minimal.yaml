abical_result: 1
model: linear
parameters:
  bias_x: {value: 0.002, sigma: 1e-6}
  bias_y: {value: -0.001, sigma: 1e-6}
  bias_z: {value: 0.0008, sigma: 1e-6}
  scale_x: {value: 1.25, sigma: 2e-6}
  scale_y: {value: 1.249, sigma: 2e-6}
  scale_z: {value: 1.252, sigma: 2e-6}
  mis_xy: {value: 1.2e-4, sigma: 5e-6}
  mis_xz: {value: -1.9e-4, sigma: 5e-6}
  mis_yx: {value: 8e-5, sigma: 5e-6}
  mis_yz: {value: 1.6e-4, sigma: 5e-6}
  mis_zx: {value: -1.3e-4, sigma: 5e-6}
  mis_zy: {value: 6e-5, sigma: 5e-6}
held: {tilt_zero: 0}
fit: {positions: 8, samples: 800, dof: 12, rms: [1e-6, 1e-6, 1e-6], sigma_source: scatter}
residuals:
  - {position: "1", tilt_deg: 35.26, rotary_deg: 0, samples: 100, residual: [0, 0, 0], normalized: [0, 0, 0], norm: 0, outlier: false}
warnings: ["a \"quoted\" warning"]
