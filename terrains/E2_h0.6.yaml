# E2_h0.6: failure study - rocks of height 0 to 0.6 (paper units)
description: failure study - rocks of height 0 to 0.6 (paper units)
seed: 2
rocks:
  height: 0.6          # paper units; rock heights uniform in [0, height * height_scale] m
  height_scale: 0.25   # metres per paper unit (trgo_jax.terrains.ROCK_HEIGHT_SCALE)
  count: 400           # rocks on the 6 m x 6 m field
  radius: [0.05, 0.15] # footprint radius range, metres
  clear_radius: 0.4    # no rock within this distance of the start (centre), metres
