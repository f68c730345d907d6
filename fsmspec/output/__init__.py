"""fsmspec/output."""
