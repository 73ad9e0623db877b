# Characterization at the weak end: a 5 mT rotating field and a film with a large hard fraction
# (70%, median H_K 8 mT). Shows the top of the paper's HME range (about 10 electrical degrees)
# and how the Lagging-domain gain drops when the film is far from saturation.
name: rotating_weak_field
field_source: rotating
rotating:
  field_mT: 5
film:
  hard_fraction: 0.7
  hard_grains: 256
  hard_hk_median_mT: 8
  hard_hk_sigma: 0.5
