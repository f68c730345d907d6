"""fsmspec/cli."""
