"""Discrete-time controllers and the nominal models they are designed from (no MuJoCo here)."""
