protocol: broken
signals: [req, ack]
channels:
  acoustic: {kind: fifo, capacity: 1, lossy: yes}
templates:
  link:
    per: link
    states:
      Idle: {initial: true, end: true}
      Wait: {timout: 10}
    transitions:
      - {from: Idle, to: Wait, do: [{send: req, to: peer, via: acoustic}]}
      - {from: Wait, to: Idle, on: {receive: akc, via: acoustic}, guard: peer + 1}
