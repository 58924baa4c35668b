"""FusionNav sim package."""
