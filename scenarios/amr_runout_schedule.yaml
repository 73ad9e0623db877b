# A sensing distance that varies along the travel: amr_schedule at 1.8 mm with a runout of
# +-0.45 mm (+-25%) over 12 mm of travel, about one runout period over the runs. The schedule,
# driven sample by sample by the field-magnitude channel, follows the distance; the nominal
# model (calibrated at 1.8 mm) does not; the in-situ calibration of the paper, on a sweep whose
# distance changes along it, is rated as any other (its verdict says what it does).
#   xmrsim run scenarios/amr_runout_schedule.yaml
name: amr_runout_schedule
scale:
  distance_mm: 1.8
  runout_amplitude_um: 450
  runout_period_mm: 12
electronics:
  field_channel_noise_mT: 0.05
compensator:
  schedule:
    sets: 5
    from_mm: 1.2
    to_mm: 2.4
    nominal_mm: 1.8
    variable: field_channel
    interpolation: geometric
