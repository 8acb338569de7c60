"""Generation time: symbolic model, CSE, printers, emitters and templates, pipeline, CLI.

Imports sympy, jinja2 and casadi; nothing under ``runtime/`` or ``solver/`` imports this package.
"""
