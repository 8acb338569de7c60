"""Emitters: each turns the prepared functions of an arm into the files of one target."""
