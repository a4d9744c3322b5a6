"""Tracking-by-detection of enrolled actors: costs, gallery, recovery, smoothing, the tracker."""
