"""Battle engines."""
