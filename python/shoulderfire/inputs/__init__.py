"""Model inputs: the parameter classes and their registry, the shooter's aim-control
presets, bursts and pulse shapes, ammunition, parameter distributions and targets."""
