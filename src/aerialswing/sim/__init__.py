"""aerialswing.sim."""
