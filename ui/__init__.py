"""The pygame helm-and-compass station (the only package that imports pygame)."""

import os

os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")   # no banner on our output
