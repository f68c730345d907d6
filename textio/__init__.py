"""textio."""
