"""Dynamic positioning physics (Ioki & Kajiwara): the 3-DOF vessel and its weather
(``vessel``), azimuth-thruster layouts (``thrusters``), thrust allocation
(``allocation``), the automatic station-keeping controller (``controller``) and the
plant a DP trial steps (``plant``)."""
