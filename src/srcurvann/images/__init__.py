"""Curvature images: per-vertex mean curvature, its color encoding and decoding."""
