"""What a person steers or commands with: the helm (keyboard, mouse, joystick axis),
the DP force input (joystick or keyboard levers), device opening with its fallback,
and joystick calibration."""
