# SCS against ACS on the built-in example scenario (starts 4 m ahead and 3 m behind the
# leader), over the threshold th and twenty seeds (acoustic losses, MAC delays, choices), 600 s
# each. Part of the study docs/study-scs-vs-acs.md (python -m tools.study); on its own:
#   hybrid sweep examples/sweeps/scs-vs-acs.yaml       # -> runs/scs-vs-acs/results.csv
#   hybrid report runs/scs-vs-acs/results.csv          # -> runs/scs-vs-acs/report.md
sweep: scs-vs-acs
description: SCS against ACS over th and seeds, the built-in example (a 7 m spread at the start)
base: example
vary:
  protocol: [acs, scs]
  th: [0.005, 0.01, 0.02, 0.04, 0.08]
  seed: {from: 1, to: 20}
