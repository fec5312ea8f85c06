"""The built-in study configs (YAML), installed as the package ``trgo_jax.config_data`` (setup.py)."""
