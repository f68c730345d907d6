# yaml-language-server: $schema=../../../fsmspec/lang/protocol.schema.json
protocol: flooding
description: >-
  Flooding on any connected graph: the source (vehicle SOURCE) sends the news to its
  neighbours, and every vehicle forwards it to all its neighbours the first time it hears it.
  Only an informed vehicle may rest, so a deadlock-free verdict says that the news reaches
  everyone; on a graph that is not connected the check finds the vehicles it never reaches.
params:
  SOURCE: {default: 0, min: 0, description: the vehicle that has the news first}
signals: [news]
channels:
  radio: {kind: fifo, capacity: 1}
templates:
  node:
    states:
      Start: {initial: true}
      Uninformed: {}
      Informed: {end: true, progress: true}
    transitions:
      - {from: Start, to: Informed, guard: self == SOURCE, do: [{send: news, to: all}]}
      - {from: Start, to: Uninformed, guard: self != SOURCE}
      - {from: Uninformed, to: Informed, on: {receive: news}, do: [{send: news, to: all}]}
      - {from: Informed, to: Informed, on: {receive: news}}
