# The example's formation with physics inside what acs.yaml's discrete-time proof can cover
# (`hybrid envelope examples/scenarios/tight.scenario.yaml`): a tight threshold (th = 0.005,
# 0.55 m), a fast optical modem with a narrow search (180 deg/s over 60 deg) and a short acoustic
# back-off (0.2 s, at most 1.6 s), so the search ends within 5 s and a message within the 5 s tick.
scenario: tight
description: the example with a tight threshold, a fast narrow optical search and a short back-off
protocol: acs
duration: 120
path: {type: race_track, straight: 30, radius: 12, start: [0, 0], heading_deg: 0}
vehicles:
  - {name: leader, preset: farol, offset: 0, start: {s: 0}}
  - {name: port, preset: farol, offset: -5, start: {s: 4}}
  - {name: starboard, preset: farol, offset: 5, start: {s: -3}}
graph: complete
estimators: {strategy: acs, th: 0.005}
acoustic: {p_loss: 0.05, backoff: 0.2, backoff_max: 1.6}
optical: {range: 100, aperture_deg: 20, rotation_rate_deg: 180, search_arc_deg: 60}
