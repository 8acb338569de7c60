"""Backends: each turns the language-neutral functions of an arm into rendered files."""
