"""Rehearsal simulator: a virtual guide camera over real footage in closed loop with the controller."""
