"""fsmspec/checks/compose."""
