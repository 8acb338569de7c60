"""Test support: independent oracles (DH product, paper eqs. 2-3), C harnesses, paths."""
