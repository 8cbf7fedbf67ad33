"""Simulation: the augmented system (state, variational equation, integrals), integrators, switches."""
