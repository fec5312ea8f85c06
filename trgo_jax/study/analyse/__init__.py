"""Analysing a study from its run folder."""
