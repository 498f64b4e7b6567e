"""Triangle-mesh I/O and topology on plain arrays: ``V (n,3) float64``, ``F (m,3) int64``."""
