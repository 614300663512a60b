positions:
  - [0, 0]
name: "a: b"
