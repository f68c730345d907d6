# yaml-language-server: $schema=../../fsmspec/lang/protocol.schema.json
protocol: relay
description: a vehicle with three or more neighbours relays what it hears; the others only listen.
signals: [news]
channels:
  acoustic: {kind: fifo, capacity: 1}
templates:
  link:
    per: link
    states:
      Idle: {initial: true, end: true}
      Relay: {end: true, progress: true}
    transitions:
      - {from: Idle, to: Relay, guard: degree >= 3, do: [{send: news}]}
      - {from: [Idle, Relay], to: Idle, on: {receive: news}}
