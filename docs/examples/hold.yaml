# yaml-language-server: $schema=../../fsmspec/lang/protocol.schema.json
protocol: hold
description: a link asks its peer over a rendezvous; each vehicle's modem is held only while a link is busy.
signals: [req]
time: {tick: 1}
inputs: [want]
resources: [modem]
channels:
  radio: {kind: rendezvous}
templates:
  link:
    per: link
    states:
      Idle: {initial: true, end: true}
      Asking: {timeout: 3, description: 'offering req until the peer takes it'}
      Busy: {progress: true, description: 'talking: the modem is taken'}
    transitions:
      - {from: Idle, to: Asking, on: {input: want}}
      - {from: Asking, to: Busy, do: [{acquire: modem}, {send: req, to: peer}]}
      - {from: Idle, to: Busy, on: {receive: req}, do: [{acquire: modem}]}
      - {from: Asking, to: Busy, on: {receive: req}, do: [{acquire: modem}]}
      - {from: Asking, to: Idle, on: timeout}
      - {from: Busy, to: Idle, do: [{release: modem}]}
