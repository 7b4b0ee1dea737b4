"""Run plumbing: building the training graph from config, checkpoints, loggers, stop signals,
data-parallel training, device helpers."""
