"""Autopilot analysis (ch. 3-5): power loss J (3.57) by the frequency-response
method, Hurwitz stability and margin maps, the Bech PID, weather-adjust
nonlinearities (describing functions, Kochenburger, J_NL), plots, and the
time-domain checks the tests compare them with (``check_*``)."""
