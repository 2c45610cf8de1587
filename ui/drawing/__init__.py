"""Drawing: bridge instruments (compass, wheel, rudder and rate-of-turn indicators,
forward view, status line) and the DP plan view, radar, force bars and thruster table."""
