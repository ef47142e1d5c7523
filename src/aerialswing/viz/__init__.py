"""aerialswing.viz."""
