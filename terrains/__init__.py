"""The named terrains, one YAML file each; installed as ``trgo_jax.terrain_data`` (setup.py) and
read by ``trgo_jax.terrains.load``."""
