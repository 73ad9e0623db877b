# A production lot of amr_default sensors (AMR, 2 mm poles), for `xmrsim sweep --sample`.
# `xmrsim run scenarios/amr_lot.yaml` runs the nominal unit. The lot, as in README.md:
#
#   xmrsim sweep scenarios/amr_lot.yaml -j 2 -o lot --count 200 --seed 2018 \
#     --sample 'scale.distance_mm=normal(1.3,0.15)' \
#     --sample 'film.hard_fraction=lognormal(0.1,0.3)' \
#     --sample 'film.hard_hk_median_mT=lognormal(20,0.15)' \
#     --sample 'scale.pitch_sigma_um=uniform(0,2)' \
#     --sample 'electronics.offset_a_mV=normal(0,3)' \
#     --sample 'electronics.offset_b_mV=normal(0,3)' \
#     --sample 'electronics.gain_mismatch=normal(0,0.01)' \
#     --sample 'electronics.phase_error_deg=normal(0,0.5)'
#
# The tolerances and why:
#   scale.distance_mm            +-0.15 mm (1 sd): mounting of the read head over the scale
#   film.hard_fraction           x/÷ 1.35 (lognormal): the film's share of hard (edge, pinning)
#                                regions varies from wafer to wafer
#   film.hard_hk_median_mT       x/÷ 1.16: their anisotropy with deposition conditions
#   scale.pitch_sigma_um         0-2 um: the scale's pole pitch errors from magnetization
#   electronics.offset_*_mV      3 mV: bridge offsets after the amplifier (gain 20)
#   electronics.gain_mismatch    1%, phase_error_deg 0.5 deg: sine/cosine channel mismatch
#                                (the ellipse correction removes most of it)
name: amr_lot
sensor: amr
scale:
  pole_length_mm: 2.0
  thickness_mm: 1.0
  remanence_T: 0.25
  distance_mm: 1.3
film:
  grains: 16
  hk_median_mT: 0.5
  hard_fraction: 0.1
  hard_grains: 1024
  hard_hk_median_mT: 20
  hard_hk_sigma: 0.7
compensator:
  domains: auto  # N chosen by the calibration sweep's fit residual, 1 to 16
