# E1: hills, Perlin noise with 3 octaves
description: hills, Perlin noise with 3 octaves
seed: 1
hills:
  octaves: 3     # Webots perlinNOctaves: octave o has 2^o lattice cells across the field
  height: 0.4    # metres, peak to peak
