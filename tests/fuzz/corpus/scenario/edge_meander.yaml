name: edge_meander
film:
  ensemble: edge_quadrature
  hard_fraction: 0
  width_um: 20
  thickness_nm: 30
  length_um: 100
  ends: rounded
  end_nodes: 16
  array_gap_um: 2
