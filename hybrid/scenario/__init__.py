"""hybrid/scenario."""
