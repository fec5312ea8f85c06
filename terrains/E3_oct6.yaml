# E3_oct6: failure study - E3 hills with 6 octaves
description: failure study - E3 hills with 6 octaves
seed: 3
hills:
  octaves: 6     # Webots perlinNOctaves: octave o has 2^o lattice cells across the field
  amplitude: 0.5   # metres: height = amplitude x the fractal sum (Webots scaling)
