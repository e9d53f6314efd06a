"""Low-level control: the NMPC path follower (paper Sec. VI)."""
