# `make compare` (benchmarks/compare.py): the controllers of the comparison besides the tuned
# l1 and npfg, which compare.py adds from its tuning pass (each a variant of a campaign spec:
# docs/campaigns.md). The plans and winds are compare.py's (--plan, --wind); it writes the
# campaign specs it flies to OUT/tuning.yaml and OUT/comparison.yaml.
controllers: [ndi, ndi_i, pd, l1, npfg]
seed: 1                 # the campaigns' draws (one sample each: nothing is dispersed)
log_rate_hz: 20         # of the timeseries kept for the overlay figures
