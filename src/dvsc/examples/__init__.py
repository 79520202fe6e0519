"""The thesis examples."""
