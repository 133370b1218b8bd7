# The dispersion study of docs/results.md#dispersion (issue 15): 1000 flights per controller
# (NDI, and the L1 and NPFG baselines with their published defaults) over the shipped plans,
# each plan x controller cell flying the same 500 draws (common random numbers).
name: dispersion
plans: [triangle, spiral]
controllers: [ndi, l1, npfg]
plants: [da42]
samples: 500
seed: 2026
sampling: lhs
dispersions:
  wind_speed_kt: {uniform: {lo: 0, hi: 30}}
  wind_from_deg: {uniform: {lo: 0, hi: 360}}
  turbulence: {choice: {values: [none, light, moderate]}}
  airspeed_kt: {uniform: {lo: 80, hi: 110}}
keep: 10
worst_by: lateral_deviation_m.max_abs
