abical_scheme: 1
name: my_design
positions:
  - [35.26, 0]
  - {tilt_deg: 35.26, rotary_deg: 90}
  - [215.26, 180]
