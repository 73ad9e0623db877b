scale:
  distance_mm: [1, 2]
seed: -1
film:
  grains: 1e9
