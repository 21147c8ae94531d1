"""Proximal Policy Optimization: the paper's on-policy baseline."""
