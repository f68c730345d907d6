# SCS without timeouts, cancel or tie-break: the one-way update handshake before the seed's fix.
# Two neighbours that announce at the same time wait for each other forever, and a lost acoustic
# packet leaves a machine waiting with no way out.
protocol: scs_naive
description: Synchronous strategy without timeouts (deadlocks).
signals: [req, ack, update]
inputs: [threshold, aligned]
resources: [modem]
channels:
  acoustic: {kind: fifo, capacity: 1, lossy: true}
  optical: {kind: rendezvous}
templates:
  link:
    per: link
    states:
      Idle: {initial: true, end: true}
      Wait: {description: 'update announced, waiting for the answer'}
      Search: {description: initiator points and sweeps the optical modem}
      Listen: {description: neighbour points and waits for the update}
      Sent: {progress: true}
      Got: {progress: true}
    transitions:
      - {from: Idle, to: Wait, on: {input: threshold},
         do: [{send: req, to: peer, via: acoustic}]}
      - {from: Wait, to: Search, on: {receive: ack, via: acoustic}, do: [{acquire: modem}]}
      - {from: Search, to: Sent, on: {input: aligned},
         do: [{send: update, to: peer, via: optical}]}
      - {from: Sent, to: Idle, do: [{release: modem}]}
      - {from: Idle, to: Listen, on: {receive: req, via: acoustic},
         do: [{acquire: modem}, {send: ack, to: peer, via: acoustic}]}
      - {from: Listen, to: Got, on: {receive: update, via: optical}}
      - {from: Got, to: Idle, do: [{release: modem}]}
