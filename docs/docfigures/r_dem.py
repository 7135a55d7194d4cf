"""Renderers (being written)."""
