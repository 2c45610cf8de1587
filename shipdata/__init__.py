"""The shipped data files (``files/``) and their loaders: ships and Table 4.2's wind
coefficients (``ships``), sea states (``seas``), DP vessels, thruster layouts, weather
and stored allocation regions (``dp``). Each reads a name, a TOML path or
``PATH#NAME``, validates with messages naming the file, table and key, and returns
sim's types. Imports sim only."""
