# The built-in example: three MEDUSA vehicles (farol preset) on the IST sea-trial race-track
# (straights of 30 m, arcs of radius 12 m), lanes at lateral offsets 0, -5 and +5 m, 0.5 m/s,
# asynchronous strategy (ACS) over a complete graph, th = 0.02 (2.2 m at K_sn = 110 m).
scenario: example
description: IST sea-trial formation, ACS, three vehicles on a race-track
protocol: acs
duration: 600
step: 0.01
seed: 1
path: {type: race_track, straight: 30, radius: 12, start: [0, 0], heading_deg: 0}
vehicles:
  - {name: leader, preset: farol, offset: 0, start: {s: 0}}
  - {name: port, preset: farol, offset: -5, start: {s: 4}}
  - {name: starboard, preset: farol, offset: 5, start: {s: -3}}
graph: complete
estimators: {strategy: acs, th: 0.02, delay_compensation: true}
coordination: {u_f: 0.5, K_u: 0.1, K_sn: 110, u_min: 0.0, u_max: 1.0, form: laplacian}
control: {surge_gain: 1.0, v_max: 1.0, sway_feedback: false}
guidance: {mode: ilos, delta: 5, sigma: 0.5}
acoustic: {sound_speed: 1500, bitrate: 640, packet_bits: 512, range: 2000, p_loss: 0.05,
           loss_model: snr, half_duplex: true, collisions: true,  # SNR model over the 5 % floor
           backoff: 1.0, backoff_max: 8.0, carrier_sense: true, inbox_expiry: 30}
optical: {range: 100, aperture_deg: 20, rotation_rate_deg: 90, search_arc_deg: 180}
current: [0.0, 0.0]
output: {sample_every: 0.1}  # metrics from min(200 s, duration / 3) on: 200 s here
