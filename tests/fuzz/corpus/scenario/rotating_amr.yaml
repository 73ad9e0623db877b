# Angle-sensor test bench: the amr_default film in a uniform 15 mT field rotating in the film
# plane (or a rotary encoder with a diametric magnet), no scale harmonics.
name: rotating_amr
field_source: rotating
rotating:
  field_mT: 15
  frequency_Hz: 10
