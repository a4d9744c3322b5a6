"""Camera behaviors: one module per behavior type."""
