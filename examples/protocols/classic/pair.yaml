# Two linked vehicles; vehicle 0 is the transmitter of examples/protocols/classic/alternating_bit.yaml
edges: [[0, 1]]
vehicles:
  0: {role: transmitter}
