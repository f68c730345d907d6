# yaml-language-server: $schema=../../../fsmspec/lang/protocol.schema.json
protocol: token_ring
description: >-
  Mutual exclusion on a ring by a circulating token: the vehicle holding it may enter its
  critical section. One file for every N: the next vehicle is (self + 1) % N.
params:
  LAPS: {default: 2, min: 1, max: 5, description: rounds each vehicle makes before it rests}
signals: [token]
channels:
  link: {kind: fifo, capacity: 1}
templates:
  node:
    variables:
      laps: {type: int, min: 0, max: 5}
    states:
      Start: {initial: true}
      Idle: {end: true}
      Critical: {progress: true, description: 'holds the token: in its critical section'}
      Done: {end: true, description: made its laps and keeps the token}
    transitions:
      - {from: Start, to: Critical, guard: self == 0}
      - {from: Start, to: Idle, guard: self != 0}
      - {from: Idle, to: Critical, on: {receive: token, from: (self + N - 1) % N}}
      - from: Critical
        to: Idle
        guard: laps + 1 < LAPS
        do: [{set: {laps: laps + 1}}, {send: token, to: (self + 1) % N}]
      - {from: Critical, to: Done, guard: laps + 1 >= LAPS}
invariants:
  mutual_exclusion: "all(not (node(i) == Critical and node(j) == Critical) for i in vehicles for j in vehicles if i < j)"
