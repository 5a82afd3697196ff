"""Closed-loop vehicle tests: each module skips without MuJoCo / PyYAML (the sim extra)."""
