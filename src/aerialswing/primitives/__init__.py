"""aerialswing.primitives."""
