# yaml-language-server: $schema=../../fsmspec/lang/protocol.schema.json
protocol: zeno
description: toggles that flip forever while timers run; time could pass in every state of that cycle, so under discrete time it is no livelock (time is fair).
signals: []
time: {tick: 1}
inputs: [flip]
templates:
  toggle:
    per: vehicle
    states:
      Up: {initial: true}
      Down: {}
    transitions:
      - {from: Up, to: Down, on: {input: flip}}
      - {from: Down, to: Up, on: {input: flip}}
  waiter:
    per: vehicle
    states:
      Wait: {initial: true, timeout: 1}
      Done: {progress: true, end: true}
    transitions:
      - {from: Wait, to: Done, on: timeout}
