# A phenomenological comparison, not a physical film: the old "hard fraction" grain ensemble
# (film.ensemble: grains), in which a free share of the film (here 70%, median H_K 8 mT) is
# declared hard. Nothing in the film's geometry or material sets that share; it is a knob that
# places the hysteresis where one wants it. Shipped only to show the top of the paper's HME range
# (about 10 electrical degrees) in a weak 5 mT rotating field and how the Lagging-domain gain
# drops when the film is far from saturation. Every other shipped AMR scenario uses the
# edge-domain strip film, whose hysteresis comes from the strips' shape (docs/film.md).
name: rotating_weak_field
field_source: rotating
rotating:
  field_mT: 5
film:
  ensemble: grains
  ends: ignored
  easy_axis_frame: strip
  grains: 16
  width_um: 1000
  length_um: 2000
  hard_fraction: 0.7
  hard_grains: 256
  hard_window: true
  hard_hk_median_mT: 8
  hard_hk_sigma: 0.5
