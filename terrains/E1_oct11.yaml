# E1_oct11: failure study - E1 hills with 11 octaves
description: failure study - E1 hills with 11 octaves
seed: 1
hills:
  octaves: 11     # Webots perlinNOctaves: octave o has 2^o lattice cells across the field
  amplitude: 0.4   # metres: height = amplitude x the fractal sum (Webots scaling)
