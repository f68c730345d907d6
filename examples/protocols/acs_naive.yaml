# ACS without timeouts, cancel or tie-break: the handshake as first drawn, before the seed's fix.
# Two neighbours whose thresholds fire together both send a request and wait for an answer that
# never comes; a lost acoustic packet leaves the requester waiting forever.
protocol: acs_naive
description: Asynchronous strategy without timeouts (deadlocks).
signals: [req, ack, data]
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
      Wait: {description: 'request sent, waiting for the answer'}
      Search: {description: initiator points and sweeps the optical modem}
      Serve: {description: responder points and waits for the optical exchange}
      Comm: {progress: true}
    transitions:
      - {from: Idle, to: Wait, on: {input: threshold},
         do: [{send: req, to: peer, via: acoustic}]}
      - {from: Wait, to: Search, on: {receive: ack, via: acoustic}, do: [{acquire: modem}]}
      - {from: Search, to: Comm, on: {input: aligned}, do: [{send: data, to: peer, via: optical}]}
      - {from: Idle, to: Serve, on: {receive: req, via: acoustic},
         do: [{acquire: modem}, {send: ack, to: peer, via: acoustic}]}
      - {from: Serve, to: Comm, on: {receive: data, via: optical}}
      - {from: Comm, to: Idle, do: [{release: modem}]}
