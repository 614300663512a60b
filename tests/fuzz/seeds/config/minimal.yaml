noise:
  sigma: 1e-5
