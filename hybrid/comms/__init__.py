"""hybrid/comms."""
