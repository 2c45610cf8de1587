"""What every report shares: HTML helpers, the study page, figure saving and JSON-safe
results."""
