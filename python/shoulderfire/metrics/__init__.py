"""Outputs and statistics: the result schema read from the core, the output registry every
analysis reads, and group statistics."""
