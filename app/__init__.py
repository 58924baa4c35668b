"""FusionNav app package."""
