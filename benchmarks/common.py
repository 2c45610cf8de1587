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

DP_PROTOCOL = """[study]
name = "bench-dp"
[[block]]
name = "main"
[[block.trial]]
name = "dp"
kind = "dp"
allocator = "{allocator}"
sector_deg = 60.0
weather = "moderate"
duration_s = {duration}
run_in_s = 10.0
start_offset = [4.0, -3.0, 3.0]
device = "{device}"
"""
"""A study of one DP station-keeping trial (Table 1, 60 deg sectors, moderate weather);
format with ``allocator``, ``duration`` (s) and ``device``."""
