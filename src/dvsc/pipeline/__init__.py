"""Design steps shared by the thesis examples and the design files (placeholder until the refactor lands)."""
