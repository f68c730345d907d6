# The design before the poll, kept as the larger workload of docs/benchmarks.md and for the
# race the link-by-link livelock check shows in it (docs/language.md, "Compositional check").
# Use scs.yaml: here Wait's timeout, already due while a busy peer holds the request,
# can win over the answer that peer sends when it takes the request, on every round.
# SCS: the synchronous communication strategy (seed §5.2.1).
#
# A vehicle runs one estimator of itself; when its error passes th the vehicle must update every
# neighbour. The handshake with each neighbour is supervised by one machine per link: the
# simulator raises the vehicle-wide `threshold` event on all of the vehicle's link machines at
# once (the checker lets each link's event fire on its own, which includes that case). The
# update flows one way: the initiator's path parameter goes to the neighbour over the optical
# link; the neighbour only answers the handshake. One optical modem per vehicle (`modem`), so a
# vehicle updates its neighbours one after another. Timeouts cancel (the seed's fix) and
# crossing requests are resolved by vehicle id: the higher id serves first. As in acs.yaml the
# initiator reserves its modem when it asks and drops a stale cancel while it waits (both found
# by the livelock check under discrete time); `time:` and the delay of `aligned` are read by
# `fsmspec check --time discrete`.
protocol: scs_v2
description: The SCS design before the poll (a due Wait timeout races the answer); livelock-free under discrete time on the rings of 2-4, undecided beyond.
signals: [req, ack, cancel, update]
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
      Wait: {timeout: 10, description: 'update announced, waiting for the answer'}
      Search: {timeout: 20, description: initiator points and sweeps the optical modem}
      Listen: {timeout: 20, description: neighbour points and waits for the update}
      Sent: {progress: true, description: the update reached the neighbour}
      Got: {progress: true, description: the neighbour's estimate was reset}
    transitions:
      # initiator: announce, wait, point, send the update one way
      - {from: Idle, to: Wait, on: {input: threshold},
         do: [{acquire: modem}, {send: req, to: peer, via: acoustic}]}
      - {from: Wait, to: Search, on: {receive: ack, via: acoustic}}
      - {from: Wait, to: Idle, on: timeout,
         do: [{release: modem}, {send: cancel, to: peer, via: acoustic}]}
      - {from: Search, to: Sent, on: {input: aligned},
         do: [{send: update, to: peer, via: optical}]}
      - {from: Search, to: Idle, on: timeout,
         do: [{release: modem}, {send: cancel, to: peer, via: acoustic}]}
      - {from: Search, to: Idle, on: {receive: cancel, via: acoustic}, do: [{release: modem}]}
      - {from: Sent, to: Idle, do: [{release: modem}]}
      # neighbour: answer, point, receive
      - {from: Idle, to: Listen, on: {receive: req, via: acoustic},
         do: [{acquire: modem}, {send: ack, to: peer, via: acoustic}]}
      - {from: Listen, to: Got, on: {receive: update, via: optical}}
      - {from: Listen, to: Idle, on: timeout,
         do: [{release: modem}, {send: cancel, to: peer, via: acoustic}]}
      - {from: Listen, to: Idle, on: {receive: cancel, via: acoustic}, do: [{release: modem}]}
      - {from: Got, to: Idle, do: [{release: modem}]}
      # crossing announcements: the higher id listens first, the lower id drops the request
      - {from: Wait, to: Listen, on: {receive: req, via: acoustic}, guard: self > peer,
         do: [{send: ack, to: peer, via: acoustic}]}
      - {from: Wait, to: Wait, on: {receive: req, via: acoustic}, guard: self < peer}
      # stale messages left by a cancel are discarded
      - {from: Idle, to: Idle, on: {receive: cancel, via: acoustic}}
      - {from: Wait, to: Wait, on: {receive: cancel, via: acoustic}}
      - {from: Idle, to: Idle, on: {receive: ack, via: acoustic}}
invariants:
  modem-serves-one-link:
    expr: "all(sum(link(i, j) in (Wait, Search, Listen, Sent, Got) for j in neighbours(i)) <= 1
           for i in vehicles)"
    description: a vehicle's optical modem serves at most one link at a time
  modem-held-while-pointing:
    expr: "all((link(i, j) in (Wait, Search, Listen, Sent, Got)) == owns(link(i, j), modem)
           for i in vehicles for j in neighbours(i))"
    description: a link machine holds its vehicle's modem exactly while it points or exchanges
  no-crossed-search:
    expr: "all(not (link(i, j) == Search and link(j, i) == Search)
           for i in vehicles for j in neighbours(i) if i < j)"
    description: two neighbours never both initiate the optical update of their link
