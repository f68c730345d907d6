# What each model of the world does to SCS against ACS: the built-in example at th = 0.02 over
# twenty seeds, in the real world (DSOR's thrusters, noisy navigation, the shared lossy acoustic
# medium) and with one model idealised at a time, then all three. Part of the study
# docs/study-scs-vs-acs.md (python -m tools.study); on its own:
#   hybrid sweep examples/sweeps/scs-vs-acs-models.yaml   # -> runs/scs-vs-acs-models/results.csv
sweep: scs-vs-acs-models
description: SCS against ACS at th = 0.02, the real world and each model idealised
base: example
vary:
  protocol: [acs, scs]
  ideal: [false, [acoustic], [thrusters], [navigation], true]
  seed: {from: 1, to: 20}
