"""hybrid/team."""
