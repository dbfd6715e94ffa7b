"""railwear: wagon_model package."""
