"""Protocols, trial logs, catalogue, replay and virtual-helmsman runs."""
