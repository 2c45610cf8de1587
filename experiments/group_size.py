"""How many virtual trials are stepped together on the batched core (experiments.grouped);
a module of its own so the command line can name them without importing the runner."""

GROUP_SIZE = 128
"""Trials stepped together when they are logged (memory: about 0.7 MB per trial per
10 minutes of samples, held until written: about 90 MB for a group of 10-minute trials)."""
MAX_GROUP_SIZE = 4096
"""The largest ``--group-size`` accepted."""
SCORE_GROUP_SIZE = 2048
"""Trials stepped together for scores only (no histories are kept)."""
LOG_STEP_BUDGET = GROUP_SIZE * 12_000
"""Trial-steps a logged group holds at most (its histories are kept until written): 128
ten-minute trials at 20 Hz, about 90 MB; a group of 2-hour trials is 10 trials."""
