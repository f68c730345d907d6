"""hybrid/sweeps."""
