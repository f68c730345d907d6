# A custom communication graph: a triangle of vehicles 0, 1, 2 and a fourth vehicle trailing 2.
edges:
  - [0, 1]
  - [1, 2]
  - [2, 0]
  - [2, 3]
