# yaml-language-server: $schema=../../../fsmspec/lang/protocol.schema.json
protocol: alternating_bit
description: >-
  The alternating bit protocol over a lossy channel: the sender repeats message m0 (then m1)
  until the acknowledgement with the same bit comes back; the receiver acknowledges every copy
  and delivers each new message once. Vehicle roles come from the attribute `role`
  (examples/protocols/classic/pair.yaml makes vehicle 0 the transmitter).
attributes:
  role: {type: enum, values: [receiver, transmitter], default: receiver}
signals: [m0, m1, a0, a1]
channels:
  radio: {kind: fifo, capacity: 2, lossy: true}
templates:
  node:
    per: link
    states:
      Start: {initial: true}
      Send0: {timeout: 5, description: 'm0 sent, waiting for a0'}
      Sent0: {progress: true, description: 'm0 acknowledged'}
      Send1: {timeout: 5, description: 'm1 sent, waiting for a1'}
      Sent1: {progress: true, description: 'm1 acknowledged'}
      Expect0: {end: true, description: 'receiver: the next message has bit 0'}
      Expect1: {end: true, description: 'receiver: the next message has bit 1'}
    transitions:
      - {from: Start, to: Send0, guard: "role == transmitter", do: [{send: m0}]}
      - {from: Start, to: Expect0, guard: "role == receiver"}
      # sender: repeat until the matching acknowledgement; stale ones are dropped
      - {from: Send0, to: Send0, on: timeout, do: [{send: m0}]}
      - {from: Send0, to: Sent0, on: {receive: a0}}
      - {from: Send0, to: Send0, on: {receive: a1}}
      - {from: Sent0, to: Send1, do: [{send: m1}]}
      - {from: Send1, to: Send1, on: timeout, do: [{send: m1}]}
      - {from: Send1, to: Sent1, on: {receive: a1}}
      - {from: Send1, to: Send1, on: {receive: a0}}
      - {from: Sent1, to: Send0, do: [{send: m0}]}
      # receiver: acknowledge every copy, deliver (move on) on a new bit
      - {from: Expect0, to: Expect1, on: {receive: m0}, do: [{send: a0}]}
      - {from: Expect0, to: Expect0, on: {receive: m1}, do: [{send: a1}]}
      - {from: Expect1, to: Expect0, on: {receive: m1}, do: [{send: a1}]}
      - {from: Expect1, to: Expect1, on: {receive: m0}, do: [{send: a0}]}
