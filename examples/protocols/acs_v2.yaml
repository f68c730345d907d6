# The design before the poll, kept as the larger workload of docs/benchmarks.md and for the
# race the link-by-link livelock check shows in it (docs/language.md, "Compositional check").
# Use acs.yaml: here Wait's timeout, already due while a busy peer holds the request,
# can win over the answer that peer sends when it takes the request, on every round.
# ACS: the asynchronous communication strategy (seed §5.2.1), one machine per link.
#
# Each vehicle runs one estimator of itself per link; when that link's estimation error passes
# th (input `threshold`) the machine asks its neighbour over the acoustic modem, waits for the
# answer, points and searches with the optical modem (one per vehicle: resource `modem`),
# exchanges path parameters in both directions over the optical link, and returns.
# Every Wait and Search state has a timeout that cancels (the seed's fix), and crossing requests
# are resolved by vehicle id: the higher id yields and answers the lower id's request. Two more
# rules, found by the livelock check under discrete time: the initiator reserves its modem when
# it asks (a request made while the modem serves another link could otherwise let the peer's
# Serve timer run out before the search starts, forever), and a cancel that arrives while
# waiting is stale (it belongs to an earlier, lost round) and is dropped, not obeyed.
# `time:` and the delay of `aligned` (the optical search takes 5 to 15 s) are read by
# `fsmspec check --time discrete`; the simulator uses its own channel and search models.
protocol: acs_v2
description: The ACS design before the poll (a due Wait timeout races the answer); livelock-free under discrete time on the rings of 2-4, undecided beyond.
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
         do: [{acquire: modem}, {send: req, to: peer, via: acoustic}]}
      - {from: Wait, to: Search, on: {receive: ack, via: acoustic}}
      - {from: Wait, to: Idle, on: timeout,
         do: [{release: modem}, {send: cancel, to: peer, via: acoustic}]}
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
         do: [{send: ack, to: peer, via: acoustic}]}
      - {from: Wait, to: Wait, on: {receive: req, via: acoustic}, guard: self < peer}
      # stale messages left by a cancel are discarded
      - {from: Idle, to: Idle, on: {receive: cancel, via: acoustic}}
      - {from: Wait, to: Wait, on: {receive: cancel, via: acoustic}}
      - {from: Idle, to: Idle, on: {receive: ack, via: acoustic}}
      - {from: Comm, to: Idle, do: [{release: modem}]}
invariants:
  modem-serves-one-link:
    expr: "all(sum(link(i, j) in (Wait, Search, Serve, Comm) for j in neighbours(i)) <= 1
           for i in vehicles)"
    description: a vehicle's optical modem serves at most one link at a time
  modem-held-while-pointing:
    expr: "all((link(i, j) in (Wait, Search, Serve, Comm)) == owns(link(i, j), modem)
           for i in vehicles for j in neighbours(i))"
    description: a link machine holds its vehicle's modem exactly while it points or exchanges
  no-crossed-search:
    expr: "all(not (link(i, j) == Search and link(j, i) == Search)
           for i in vehicles for j in neighbours(i) if i < j)"
    description: two neighbours never both initiate the optical exchange of their link
