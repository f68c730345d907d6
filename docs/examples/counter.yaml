protocol: counter
signals: []
templates:
  counter:
    variables:
      n: {type: int, min: 0, max: 2}
    states:
      Count: {initial: true, end: true}
    transitions:
      - {from: Count, to: Count, do: [{set: {n: n + 1}}]}
