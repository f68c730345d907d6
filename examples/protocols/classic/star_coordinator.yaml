# A star of four vehicles; the centre, vehicle 0, coordinates two_phase_commit.yaml
edges: [[0, 1], [0, 2], [0, 3]]
vehicles:
  0: {role: coordinator}
