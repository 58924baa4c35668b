"""FusionNav nav package."""
