"""aerialswing.control."""
