"""Protocols, trial logs, catalogue, replay and virtual-helmsman runs, on floors
(experiments.floors: foundations < log < kinds < study < trial < runs < limits; a module
imports only its own floor or below)."""
