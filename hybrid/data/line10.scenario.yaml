# Ten MEDUSA vehicles (farol preset) line abreast on a race-track like the example's but wider
# (straights of 60 m, arcs of radius 30 m, so that the inner lane keeps a 12 m arc): lanes at
# lateral offsets -18 to +18 m every 4 m, 0.5 m/s, asynchronous strategy (ACS) over a ring: each
# vehicle is linked to its neighbours in the line, and the two wing vehicles (36 m apart, within
# optical range) to each other, 10 links.
scenario: line10
description: ten vehicles line abreast, ACS over a ring, race-track of radius 30 m
protocol: acs
duration: 600
step: 0.01
seed: 1
path: {type: race_track, straight: 60, radius: 30, start: [0, 0], heading_deg: 0}
vehicles:
  - {name: v0, preset: farol, offset: -18, start: {s: 0}}
  - {name: v1, preset: farol, offset: -14, start: {s: 3}}
  - {name: v2, preset: farol, offset: -10, start: {s: -2}}
  - {name: v3, preset: farol, offset: -6, start: {s: 4}}
  - {name: v4, preset: farol, offset: -2, start: {s: -3}}
  - {name: v5, preset: farol, offset: 2, start: {s: 1}}
  - {name: v6, preset: farol, offset: 6, start: {s: -4}}
  - {name: v7, preset: farol, offset: 10, start: {s: 2}}
  - {name: v8, preset: farol, offset: 14, start: {s: -1}}
  - {name: v9, preset: farol, offset: 18, start: {s: 3}}
graph: ring
estimators: {strategy: acs, th: 0.02, delay_compensation: true}
coordination: {u_f: 0.5, K_u: 0.1, K_sn: 110, u_min: 0.0, u_max: 1.0, form: laplacian}
control: {surge_gain: 1.0, v_max: 1.0, sway_feedback: false}
guidance: {mode: ilos, delta: 5, sigma: 0.5}
acoustic: {sound_speed: 1500, bitrate: 640, packet_bits: 512, range: 2000, p_loss: 0.05,
           loss_model: snr, half_duplex: true, collisions: true,
           backoff: 1.0, backoff_max: 8.0, carrier_sense: true, inbox_expiry: 30}
optical: {range: 100, aperture_deg: 20, rotation_rate_deg: 90, search_arc_deg: 180}
current: [0.0, 0.0]
output: {sample_every: 0.1}
