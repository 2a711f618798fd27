"""Solving: ``simulate`` and ``simulate_batch`` on the Rust core, and their result objects."""
