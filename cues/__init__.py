"""Cues: one module per cue type."""
