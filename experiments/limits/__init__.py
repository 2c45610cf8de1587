"""The allowable limits by simulation (Hasegawa 1982, ch. 2.4): a population of
human-limited virtual helmsmen steers a grid of ships on the batched core; the
difficulty chart, the scores against theta_c and the checks of the seed's claims."""
