"""Experiments: the demonstration, the paper's experiment and batch runs."""
