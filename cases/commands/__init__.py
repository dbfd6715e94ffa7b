"""railwear: cases/commands package."""
