"""Running simulation batches past one machine (optional extras)."""
