"""Plots (matplotlib): every figure takes ``ax=`` and returns it."""
