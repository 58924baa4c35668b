"""FusionNav hardware package."""
