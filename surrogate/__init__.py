"""railwear: surrogate package."""
