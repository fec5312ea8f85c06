# E3: hills, Perlin noise with 5 octaves, other seed and amplitude
description: hills, Perlin noise with 5 octaves, other seed and amplitude
seed: 3
hills:
  octaves: 5     # Webots perlinNOctaves: octave o has 2^o lattice cells across the field
  amplitude: 0.5   # metres: height = amplitude x the fractal sum (Webots scaling)
