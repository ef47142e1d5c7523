"""aerialswing.planning."""
