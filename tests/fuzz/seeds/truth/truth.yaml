bias_x: 0.0021
bias_y: -0.0014
scale_x: 1.2504
scale_y: 1.2487
scale_z: 1.2519
mis_xy: 0.00012
mis_zy: -0.00005
