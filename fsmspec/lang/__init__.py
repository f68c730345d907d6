"""fsmspec/lang."""
