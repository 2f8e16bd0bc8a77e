"""CoralVLM records: generation or loading, validation, wild screening, splits, dHash."""
