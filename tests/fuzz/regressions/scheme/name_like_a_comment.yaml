positions:
  - [0, 0]
name: "#x"
