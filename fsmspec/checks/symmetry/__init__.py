"""fsmspec/checks/symmetry."""
