# E1: hills, Perlin noise with 3 octaves
description: hills, Perlin noise with 3 octaves
seed: 1
hills:
  octaves: 3     # Webots perlinNOctaves: octave o has 2^o lattice cells across the field
  amplitude: 0.4   # metres: height = amplitude x the fractal sum (Webots scaling)
