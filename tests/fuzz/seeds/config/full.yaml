abical_config: 1
plan:
  scheme: eight
  samples_per_position: 20
noise:
  sigma: 1e-5
  sigma_floor: 0
  angle_sigma_arcsec: 0
model:
  type: full
  turntable: [tilt_axis_level]
  held: {tilt_zero: 0}
robust:
  loss: huber
  loss_scale: 3
sensor:
  output_unit: mA
  nominal_scale: 1.25
qa:
  scale_x: {min: 1.2, max: 1.3, drift: 0.001}
