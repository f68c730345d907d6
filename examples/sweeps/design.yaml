# A random sample over the design parameters a user tunes: protocol, th, the handshake and
# search timeouts, the optical aperture, team size, topology and a cross current.
#   hybrid sweep examples/sweeps/design.yaml && hybrid report runs/design/results.csv
sweep: design
description: random sample over protocol, th, timeouts, aperture, team size, topology, current
base: example
set: {duration: 300, output.converged_after: 150}
mode: random
samples: 40
sample_seed: 1
vary:
  protocol: [acs, scs]
  th: {uniform: [0.005, 0.04]}
  timeouts.Wait: [5, 10, 20]
  timeouts.Search: [10, 20, 40]
  aperture: [10, 20, 40]
  N: [3, 4, 5]
  topology: [complete, ring]
  current: [[0.0, 0.0], [0.1, 0.0], [0.0, 0.1]]
  seed: {from: 1, to: 1000}
