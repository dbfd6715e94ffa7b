"""railwear: cases package."""
