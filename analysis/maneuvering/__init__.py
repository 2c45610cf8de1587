"""Standard maneuvers judged: the IMO maneuvering criteria and the maneuver figures."""
