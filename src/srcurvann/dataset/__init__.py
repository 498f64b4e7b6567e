"""Building the data set: procedural shapes, model selection, splits and perforation."""
