# yaml-language-server: $schema=../../fsmspec/lang/protocol.schema.json
protocol: hello_cap1
description: hello with one-message queues (deadlocks).
signals: [hello, welcome]
channels:
  acoustic: {kind: fifo, capacity: 1}
templates:
  link:
    per: link
    states:
      Start: {initial: true}
      Wait: {description: 'hello sent, waiting for the answer'}
      Done: {end: true, progress: true}
    transitions:
      - {from: Start, to: Wait, do: [{send: hello}]}
      - {from: Wait, to: Done, on: {receive: welcome}}
      # answer a neighbour's hello in every state
      - {from: Start, to: Start, on: {receive: hello}, do: [{send: welcome}]}
      - {from: Wait, to: Wait, on: {receive: hello}, do: [{send: welcome}]}
      - {from: Done, to: Done, on: {receive: hello}, do: [{send: welcome}]}
