# yaml-language-server: $schema=../../fsmspec/lang/protocol.schema.json
protocol: retry
description: both ends ask at once, neither can answer while asking; both time out, cancel and retry.
signals: [req]
channels:
  radio: {kind: rendezvous}
templates:
  link:
    per: link
    states:
      Idle: {initial: true}
      Asking: {timeout: 5, description: 'offering req until the peer takes it'}
      Linked: {end: true, progress: true}
    transitions:
      - {from: Idle, to: Asking}
      - {from: Idle, to: Linked, on: {receive: req}}
      - {from: Asking, to: Linked, do: [{send: req}]}
      - {from: Asking, to: Idle, on: timeout}   # cancel, and retry later
