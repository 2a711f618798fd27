"""Shared utilities: the exceptions, the input checks, file writes, the progress bar,
sketches and unit-headed tables. Imports nothing above it."""
