"""Geometric evaluation of repairs against the ground truth."""
