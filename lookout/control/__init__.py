"""Control system for framing actors (paper section "Control system for framing actors")."""
