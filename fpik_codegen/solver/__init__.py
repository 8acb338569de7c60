"""The Python fixed-point solver: loop, step rules, deformations F, diagnostics, results."""
