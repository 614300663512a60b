positions:
  - [0, 0]
name: "tab\there\r\nnew \\ \"q\" \x01"
