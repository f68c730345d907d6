"""hybrid/vehicle."""
