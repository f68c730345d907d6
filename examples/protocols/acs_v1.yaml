# The previous recommended design, kept for its livelock (README, "Invariants, livelocks,
# time and symmetry"; tests/fsmspec/test_protocol_findings.py). Use acs.yaml.
# ACS: the asynchronous communication strategy (seed §5.2.1), one machine per link.
#
# Each vehicle runs one estimator of itself per link; when that link's estimation error passes
# th (input `threshold`) the machine asks its neighbour over the acoustic modem, waits for the
# answer, points and searches with the optical modem (one per vehicle: resource `modem`),
# exchanges path parameters in both directions over the optical link, and returns.
# Every Wait and Search state has a timeout that cancels (the seed's fix), and crossing requests
# are resolved by vehicle id: the higher id yields and answers the lower id's request.
protocol: acs_v1
description: The previous ACS design (modem taken after the answer, stale cancels obeyed); it livelocks under discrete time.
signals: [req, ack, cancel, data]
time: {tick: 5}
inputs: [threshold, {name: aligned, delay: [5, 15]}]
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
      # crossing requests: the higher id yields and serves; the lower id drops the peer's request
      - {from: Wait, to: Serve, on: {receive: req, via: acoustic}, guard: self > peer,
         do: [{acquire: modem}, {send: ack, to: peer, via: acoustic}]}
      - {from: Wait, to: Wait, on: {receive: req, via: acoustic}, guard: self < peer}
      # stale messages left by a cancel are discarded
      - {from: [Idle, Wait], to: Idle, on: {receive: cancel, via: acoustic}}
      - {from: Idle, to: Idle, on: {receive: ack, via: acoustic}}
      - {from: Comm, to: Idle, do: [{release: modem}]}
invariants:
  modem-serves-one-link:
    expr: "all(sum(link(i, j) in (Search, Serve, Comm) for j in neighbours(i)) <= 1
           for i in vehicles)"
    description: a vehicle's optical modem serves at most one link at a time
  modem-held-while-pointing:
    expr: "all((link(i, j) in (Search, Serve, Comm)) == owns(link(i, j), modem)
           for i in vehicles for j in neighbours(i))"
    description: a link machine holds its vehicle's modem exactly while it points or exchanges
  no-crossed-search:
    expr: "all(not (link(i, j) == Search and link(j, i) == Search)
           for i in vehicles for j in neighbours(i) if i < j)"
    description: two neighbours never both initiate the optical exchange of their link
