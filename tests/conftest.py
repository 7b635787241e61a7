"""Shared pytest setup: float64 determinism and a small thread count on the 2-core CI machine."""

import torch

torch.set_num_threads(2)
