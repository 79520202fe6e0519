"""Thesis studies as library calls (one module per example)."""
