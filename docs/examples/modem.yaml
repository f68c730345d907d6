# yaml-language-server: $schema=../../fsmspec/lang/protocol.schema.json
protocol: modem
description: each link points the vehicle's one optical modem; invariants say what must hold.
signals: [req]
resources: [modem]
channels:
  acoustic: {kind: fifo, capacity: 1}
templates:
  link:
    per: link
    states:
      Idle: {initial: true, end: true}
      Point: {description: the modem points at the peer}
    transitions:
      - {from: Idle, to: Point, do: [{acquire: modem}, {send: req, to: peer, via: acoustic}]}
      - {from: Point, to: Idle, do: [{release: modem}]}
      - {from: [Idle, Point], to: Idle, on: {receive: req, via: acoustic}}
invariants:
  one-link-per-modem:
    expr: "all(sum(link(i, j) == Point for j in neighbours(i)) <= 1 for i in vehicles)"
    description: a vehicle's modem serves at most one link
  pointing-holds-the-modem: >-
    all(implies(link(i, j) == Point, owns(link(i, j), modem))
        for i in vehicles for j in neighbours(i))
  queues-bounded: "all(queued(acoustic, i, j) <= 1 for i in vehicles for j in neighbours(i))"
  not-both-pointing: >-
    all(not (link(i, j) == Point and link(j, i) == Point)
        for i in vehicles for j in neighbours(i) if i < j)
