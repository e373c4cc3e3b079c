"""Perception from one 2D laser: scans, legs, people tracks, groups, scan matching and maps."""
