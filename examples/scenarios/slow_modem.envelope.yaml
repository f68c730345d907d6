# the timing envelope of scenario slow_modem for protocol acs, derived by `hybrid envelope`
# check under it: fsmspec check PROTOCOL --time discrete --envelope FILE
format: fsmspec-envelope
version: 1
protocol: acs
tick_s: 5.0
latency_s: 2.413278
inputs:
  aligned: [0.0, 27.333333]
source:
  scenario: slow_modem
  pointing_error_deg: 21.988
  estimate_chord_m: 1.7918
  closest_lane_m: 5.0
  backoff_cap_s: 1.6
  packet_s: 0.8
  propagation_s: 0.013278
  spread_m: 19.916667
  rotation_rate_deg_s: 30.0
  aperture_deg: 20.0
  search_arc_deg: 60.0
  dwell_s: 5.333333
  covered: false
