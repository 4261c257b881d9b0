"""Linear models of the loops: the chapter 8 force loop's sampled-data
stability, its gain margins and a gain rule (force_loop)."""
