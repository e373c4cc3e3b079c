"""Plots, animations and the interactive window. Needs the ``viz`` (or ``interactive``) extra."""
