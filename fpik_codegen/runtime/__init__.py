"""Run time: load a generated folder (NumPy module, compiled C, CasADi functions) and the C
trackers. Imports numpy and ctypes, never the generator (sympy, jinja2, yaml).
"""
