"""The example behaviours shipped with the package (``*.txt`` behaviour files)."""
