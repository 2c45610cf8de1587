"""The pygame helm-and-compass station (the only package that imports pygame)."""
