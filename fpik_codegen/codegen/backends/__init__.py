"""Backends: code generators of more than one module, each in a package of its own."""
