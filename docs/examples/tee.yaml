# a T: vehicle 1 linked to 0, 2 and 3
edges: [[0, 1], [1, 2], [1, 3]]
