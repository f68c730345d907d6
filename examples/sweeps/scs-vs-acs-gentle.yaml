# The same comparison from a gentle start: the two wing vehicles start 0.5 m ahead and 0.5 m
# behind the leader instead of 4 m and 3 m, so what th does at equilibrium is not masked by
# the transient of forming up. Part of docs/study-scs-vs-acs.md (python -m tools.study).
sweep: scs-vs-acs-gentle
description: SCS against ACS over th and seeds, from a gentle start (1 m spread)
base: example
set: {vehicles.1.start.s: 0.5, vehicles.2.start.s: -0.5}
vary:
  protocol: [acs, scs]
  th: [0.0025, 0.005, 0.01, 0.02]
  seed: {from: 1, to: 20}
