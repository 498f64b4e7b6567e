"""Machinery shared by every stage: config, executor, atomic output, seeding."""
