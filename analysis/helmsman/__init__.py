"""The helmsman's side of a course-keeping trial (ch. 2): cross-spectra, the
describing function (2.6), loop measures, the McRuer fit, scores, the difficulty
chart (Fig. 2.19), per-trial analysis, figures and report pages."""
