"""Pictures: ``render`` (top-down frames of the env), ``figures`` (the reproduction's PNGs)."""
