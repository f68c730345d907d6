# yaml-language-server: $schema=../../fsmspec/lang/protocol.schema.json
protocol: request_timeout
# For which timeouts T does no requester give up?
#   fsmspec check request_timeout.yaml -n 2 -t line --time discrete --set T=4..8
description: >-
  A requester gives up when the answer has not come within its timeout T; an answer takes
  2 to 6 s to prepare.
params:
  T: {type: duration, default: 4, min: 1, max: 60, description: how long a requester waits}
time: {tick: 1}
signals: [req, ans]
channels:
  acoustic: {kind: fifo, capacity: 1}
inputs:
  - {name: prepared, delay: [2, 6]}
templates:
  ask:
    per: link
    states:
      Start: {initial: true}
      Wait: {timeout: T, description: 'req sent, waiting for the answer'}
      Done: {end: true, progress: true}
      GaveUp: {description: 'the answer came too late: a failure (not an end state)'}
    transitions:
      - {from: Start, to: Wait, do: [{send: req}]}
      - {from: Wait, to: Done, on: {receive: ans}}
      - {from: Wait, to: GaveUp, on: timeout}
  serve:
    per: link
    states:
      Idle: {initial: true, end: true}
      Prepare: {}
    transitions:
      - {from: Idle, to: Prepare, on: {receive: req}}
      - {from: Prepare, to: Idle, on: {input: prepared}, do: [{send: ans}]}
