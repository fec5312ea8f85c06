# E1_oct6: failure study - E1 hills with 6 octaves
description: failure study - E1 hills with 6 octaves
seed: 1
hills:
  octaves: 6     # Webots perlinNOctaves: octave o has 2^o lattice cells across the field
  height: 0.4    # metres, peak to peak
