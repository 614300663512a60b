# abical config: the classical twelve-position (tumble) calibration of a quartz-flex ABI
# (output in mA). Compare with eight_position.yaml:
#   abical calibrate configs/twelve_position.yaml datasets/abi_twelve.csv
# Every key is optional; a key left out takes the default given in
# include/abical/config.h. Unknown keys are refused (all of them at once).
abical_config: 1              # format marker; ignored

# The plan of a run: what `simulate`, `design` and `montecarlo` use where no
# flag overrides it. `calibrate` does not filter by it: the positions come
# from the angles in the data.
plan:
  scheme: twelve              # eight | twelve | path to a scheme YAML of (tilt, rotary) pairs
  tilt_deg: 35.264389682754654  # theta1 of the eight scheme, deg: unused by twelve
  samples_per_position: 1000  # samples averaged at each position (1000 s at 1 Hz)

# Noise of the readings.
noise:
  sigma: 4.0e-7               # per-sample output noise, 1 sigma, mA (0.32 ug): plan and prediction only;
                              # the fit takes each position's own scatter from the data
  sigma_floor: 0.0            # lower bound on a position's per-sample scatter in the fit, mA
                              # (set it to resolution/sqrt(12) for quantised outputs; 0 = none)
  angle_sigma_arcsec: 0.0     # random table angle-setting error per position, 1 sigma, arcsec
                              # (0 = an ideal table; adds G Sigma_angle G^T to each position's noise)

# What is estimated.
model:
  type: full                  # full (Ceres, docs/model.md's exact model) | linear (the paper's v = K f + V0);
                              # with no turntable errors and no k2 the two give the same fit
  turntable: []               # turntable errors to estimate: tilt_zero, tilt_axis_level, rotary_nonorth,
                              # tilt_scale, rotary_scale, tilt_h1c, tilt_h1s, rotary_h1c, rotary_h1s, all
                              # (full model only; refused when the positions cannot separate them)
  nonlinearity: false         # estimate k2_x, k2_y, k2_z (full model only)
  hold_unobservable: false    # true: hold what the positions cannot separate instead of refusing
  held: {}                    # values of parameters not estimated, e.g. {tilt_zero: 0.0}; default 0

# Robust fitting (full model) and outlier listing.
robust:
  loss: none                  # none | huber | cauchy: loss on the whitened residual of a position
  loss_scale: 3.0             # where the loss starts to bend, in sigma of the whitened residual
  outlier_threshold: 4.0      # a position whose normalised residual exceeds this (sigma) is listed

# The sensor, for people: summaries show bias in ug and scale in ppm against these.
sensor:
  output_unit: mA             # V | mA | counts | g: the unit of vx, vy, vz
  nominal_scale: 1.25         # output units per g; ppm deviations of scale are against it

# Acceptance limits per parameter (docs/model.md names, file units: mA, mA/g, rad).
# min/max: allowed range of the value; drift: allowed |change| between two
# calibrations (0 = not checked).
qa:
  bias_x: {min: -5.0e-3, max: 5.0e-3, drift: 1.25e-4}   # +-4 mg; drift 100 ug
  bias_y: {min: -5.0e-3, max: 5.0e-3, drift: 1.25e-4}
  bias_z: {min: -5.0e-3, max: 5.0e-3, drift: 1.25e-4}
  scale_x: {min: 1.20, max: 1.30, drift: 1.25e-4}       # 1.25 mA/g +-4 %; drift 100 ppm
  scale_y: {min: 1.20, max: 1.30, drift: 1.25e-4}
  scale_z: {min: 1.20, max: 1.30, drift: 1.25e-4}
  mis_xy: {min: -3.4e-4, max: 3.4e-4, drift: 2.4e-5}    # +-70 arcsec; drift 5 arcsec
  mis_xz: {min: -3.4e-4, max: 3.4e-4, drift: 2.4e-5}
  mis_yx: {min: -3.4e-4, max: 3.4e-4, drift: 2.4e-5}
  mis_yz: {min: -3.4e-4, max: 3.4e-4, drift: 2.4e-5}
  mis_zx: {min: -3.4e-4, max: 3.4e-4, drift: 2.4e-5}
  mis_zy: {min: -3.4e-4, max: 3.4e-4, drift: 2.4e-5}
