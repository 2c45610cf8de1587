"""The physics of the simulator: ship, steering gear, disturbances, fixed-step core.

numpy/scipy only: no pygame, no wall clock, no global random state.
"""
