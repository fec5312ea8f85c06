# The failure study of failure.yaml on MuJoCo Warp (docs/simulation.md), for an NVIDIA GPU.
extends: failure
name: failure_warp
backend: mjx
simulation: {impl: warp}
