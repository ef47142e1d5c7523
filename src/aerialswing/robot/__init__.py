"""aerialswing.robot."""
