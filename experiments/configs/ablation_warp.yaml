# The ablation of ablation.yaml on MuJoCo Warp (docs/simulation.md), for an NVIDIA GPU: the same
# protocol in its own run folder (a study does not mix implementations).
extends: ablation
name: ablation_warp
backend: mjx
simulation: {impl: warp}
