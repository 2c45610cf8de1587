"""Shared benchmark inputs."""

ONE_TRIAL_PROTOCOL = """[study]
name = "bench"
[[block]]
name = "main"
[[block.trial]]
name = "A10-10"
ship = "A10-10"
sea = "heavy"
duration_s = {duration}
run_in_s = 60.0
"""
"""A study of one A10-10 trial in the heavy sea; format with ``duration`` (s)."""
