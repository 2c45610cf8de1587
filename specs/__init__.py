"""Typed trial specifications, parsed once from a protocol or a sidecar and passed
everywhere below: the simulation, the sessions, replay and analysis.

``identity`` (where a trial sits in a study), ``course`` (course keeping),
``dp`` (dynamic positioning), ``operators`` (virtual helmsmen and the automatic DP
controller, between protocol tables and sim's typed parameters). Imports sim and
shipdata only.
"""
