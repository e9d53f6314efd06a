"""Closed-loop simulation: plant, drivers, the loop and its run log (paper Sec. VII)."""
