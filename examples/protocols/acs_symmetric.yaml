# ACS without id priority: the asynchronous strategy of acs.yaml, symmetric in the vehicles.
#
# Each vehicle runs one estimator of itself per link; when that link's estimation error passes
# th (input `threshold`) the machine asks its neighbour over the acoustic modem, waits for the
# answer, points and searches with the optical modem (one per vehicle: resource `modem`),
# exchanges path parameters in both directions over the optical link, and returns.
# Every Wait and Search state has a timeout that cancels (the seed's fix). Crossing requests are
# not resolved by vehicle id: both ends drop the other's request and time out. No guard names a
# vehicle, so every automorphism of the graph is a symmetry (fsmspec check --symmetry); the
# price is that two neighbours can keep crossing and cancelling (a non-progress cycle, not a
# deadlock).
protocol: acs_symmetric
description: Asynchronous strategy with timeouts and cancel, no id priority (symmetric).
signals: [req, ack, cancel, data]
inputs: [threshold, aligned]
resources: [modem]
channels:
  acoustic: {kind: fifo, capacity: 1, lossy: true}
  optical: {kind: rendezvous}
templates:
  link:
    per: link
    states:
      Idle: {initial: true, end: true, description: nothing pending on this link}
      Wait: {timeout: 10, description: 'request sent, waiting for the answer'}
      Search: {timeout: 20, description: initiator points and sweeps the optical modem}
      Serve: {timeout: 20, description: responder points and waits for the optical exchange}
      Comm: {progress: true, description: path parameters exchanged over the optical link}
    transitions:
      # initiator
      - {from: Idle, to: Wait, on: {input: threshold},
         do: [{send: req, to: peer, via: acoustic}]}
      - {from: Wait, to: Search, on: {receive: ack, via: acoustic}, do: [{acquire: modem}]}
      - {from: Wait, to: Idle, on: timeout, do: [{send: cancel, to: peer, via: acoustic}]}
      - {from: Search, to: Comm, on: {input: aligned}, do: [{send: data, to: peer, via: optical}]}
      - {from: Search, to: Idle, on: timeout,
         do: [{release: modem}, {send: cancel, to: peer, via: acoustic}]}
      - {from: Search, to: Idle, on: {receive: cancel, via: acoustic}, do: [{release: modem}]}
      # responder
      - {from: Idle, to: Serve, on: {receive: req, via: acoustic},
         do: [{acquire: modem}, {send: ack, to: peer, via: acoustic}]}
      - {from: Serve, to: Comm, on: {receive: data, via: optical}}
      - {from: Serve, to: Idle, on: timeout,
         do: [{release: modem}, {send: cancel, to: peer, via: acoustic}]}
      - {from: Serve, to: Idle, on: {receive: cancel, via: acoustic}, do: [{release: modem}]}
      # crossing requests: each end drops the other's request; both time out and cancel
      - {from: Wait, to: Wait, on: {receive: req, via: acoustic}}
      # stale messages left by a cancel are discarded
      - {from: [Idle, Wait], to: Idle, on: {receive: cancel, via: acoustic}}
      - {from: Idle, to: Idle, on: {receive: ack, via: acoustic}}
      - {from: Comm, to: Idle, do: [{release: modem}]}
