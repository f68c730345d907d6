"""fsmspec/checks."""
