"""railwear: wear package."""
