# A production lot of amr_default sensors (AMR, 2 mm poles), for `xmrsim sweep --sample`.
# `xmrsim run scenarios/amr_lot.yaml` runs the nominal unit. The lot, as in docs/sweeps.md:
#
#   xmrsim sweep scenarios/amr_lot.yaml -j 2 -o lot --count 200 --seed 2018 \
#     --sample 'scale.distance_mm=normal(1.3,0.15)' \
#     --sample 'film.width_um=normal(20,0.3)' \
#     --sample 'film.thickness_nm=normal(30,1)' \
#     --sample 'film.hk_median_mT=lognormal(0.5,0.1)' \
#     --sample 'film.hk_sigma=uniform(0.2,0.4)' \
#     --sample 'film.easy_axis_mean_deg=normal(0,1)' \
#     --sample 'scale.pitch_sigma_um=uniform(0,2)' \
#     --sample 'electronics.offset_a_mV=normal(0,3)' \
#     --sample 'electronics.offset_b_mV=normal(0,3)' \
#     --sample 'electronics.gain_mismatch=normal(0,0.01)' \
#     --sample 'electronics.phase_error_deg=normal(0,0.5)'
#
# The tolerances are on physical quantities of the strips, the scale and the electronics. Each is
# an engineering assumption of a typical process, stated with its reason (and a source where one
# gives the quantity) so that it can be replaced by a measured one:
#   scale.distance_mm            +-0.15 mm (1 sd): mounting of the read head over the scale
#                                (assumption; a datasheet air gap for 2 mm poles is about 1 mm)
#   film.width_um                +-0.3 um (1 sd): the strips' line width after lithography and
#                                etch of a 20 um line (assumption); the edges' demagnetizing
#                                field scales with thickness / width
#   film.thickness_nm            +-1 nm (1 sd, about 3%): sputter thickness uniformity across a
#                                wafer (assumption)
#   film.hk_median_mT            x/÷ 1.1 (lognormal): the induced anisotropy of permalloy varies
#                                with the deposition and anneal; ion-beam sputtered Ni80Fe20
#                                films show H_K of about 4 Oe = 0.4 mT (IBM Research, J. Magn.
#                                Magn. Mater., 1992, "Magnetic characterization of ion-beam
#                                sputter deposited permalloy thin films")
#   film.hk_sigma                0.2-0.4: the dispersion of H_K within the film; rf-probe maps
#                                of NiFe films find local H_K spread at random over the surface,
#                                consistent with the film's Delta-90 dispersion measurement
#   film.easy_axis_mean_deg      +-1 deg (1 sd): the induced axis against the chip, set by the
#                                field applied during deposition and anneal (field-induced
#                                uniaxial anisotropy of NiFe films, Nature 193:565, 1962); its
#                                angle error shows in an AMR angle detector (Wieberdink and
#                                Eijkel, IEEE Trans. Magn. 25:4278, 1989)
#   scale.pitch_sigma_um         0-2 um: the scale's pole pitch errors from magnetization
#                                (assumption)
#   electronics.offset_*_mV      3 mV: bridge offsets after the amplifier (gain 20; assumption)
#   electronics.gain_mismatch    1%, phase_error_deg 0.5 deg: sine/cosine channel mismatch
#                                (the ellipse correction removes most of it; assumption)
# No free "hard fraction": the hysteresis follows from the strips' geometry (docs/film.md).
name: amr_lot
