"""DP trials: station keeping, force following, J (25), slew limits and azimuth
reversals per trial and per allocator, figures and report pages."""
