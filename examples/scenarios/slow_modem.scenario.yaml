# tight.scenario.yaml with a slow optical modem (30 deg/s instead of 180, dwell 5.3 s by default):
# its worst optical search takes 27 s, beyond acs.yaml's declared `aligned` delay of 5-15 s and
# Search's 20 s timeout (`hybrid envelope examples/scenarios/slow_modem.scenario.yaml`).
scenario: slow_modem
description: the example with an optical modem that turns at 30 deg/s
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
optical: {range: 100, aperture_deg: 20, rotation_rate_deg: 30, search_arc_deg: 60}
