motion:
  validation:
    step_deg: 1e-300
    profile: sinusoidal
    cycles: 100000
