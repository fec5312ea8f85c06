# E3_oct8: failure study - E3 hills with 8 octaves
description: failure study - E3 hills with 8 octaves
seed: 3
hills:
  octaves: 8     # Webots perlinNOctaves: octave o has 2^o lattice cells across the field
  amplitude: 0.5   # metres: height = amplitude x the fractal sum (Webots scaling)
