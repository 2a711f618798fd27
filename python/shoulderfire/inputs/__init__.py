"""Model inputs: the parameter classes and their registry, bursts and pulse shapes,
ammunition, parameter distributions and targets."""
