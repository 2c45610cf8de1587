"""Analyses of ships and trials: frequency responses, spectra, describing functions, scores."""
