"""fsmspec/semantics."""
