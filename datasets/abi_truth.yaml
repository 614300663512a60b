# The simulated quartz-flex ABI behind datasets/abi_eight.csv and
# datasets/abi_twelve.csv (docs/model.md names; output in mA, angles in rad).
# Parameters left out (k2_*, tilt_zero, tilt_axis_level, rotary_nonorth) are 0:
# a linear sensor on an ideal table, so the paper's 12-parameter model is exact.
bias_x: 4.1e-3                   # mA  (+3279 ug at 1.2504 mA/g)
bias_y: -3.7e-3                  # mA  (-2963 ug)
bias_z: 3.2e-3                   # mA  (+2556 ug)
scale_x: 1.2504                  # mA/g (+320 ppm of 1.25)
scale_y: 1.2487                  # mA/g (-1040 ppm)
scale_z: 1.2519                  # mA/g (+1520 ppm)
mis_xy: 1.2120342027738399e-04   # rad, +25 arcsec
mis_xz: -1.939254724438144e-04   # rad, -40 arcsec
mis_yx: 8.726646259971648e-05    # rad, +18 arcsec
mis_yz: 1.5998851476614688e-04   # rad, +33 arcsec
mis_zx: -1.308996938995747e-04   # rad, -27 arcsec
mis_zy: 5.817764173314432e-05    # rad, +12 arcsec
