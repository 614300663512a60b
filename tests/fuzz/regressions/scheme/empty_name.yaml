positions:
  - [0.1, 0]
name: ""
