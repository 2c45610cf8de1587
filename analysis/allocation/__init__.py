"""Thrust-allocation studies (Ioki & Kajiwara): the designed command series, J (25),
slew demand, the rate-limited follower, region counting, the allocator comparison and
its plots."""
