"""hybrid/run."""
