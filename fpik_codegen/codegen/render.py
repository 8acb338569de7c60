"""The jinja2 environment and the rendered-file record.

Templates live in the repository's top-level ``templates/`` (one folder per target language),
installed as the package data ``fpik_codegen/templates`` (a mapping in pyproject.toml). The
environment is strict (undefined names are errors) and keeps whitespace predictable, so templates
stay thin loops over lists prepared in Python.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any

import jinja2

from fpik_codegen import __version__


@dataclass(frozen=True)
class RenderedFile:
    """A generated file: its name inside the output folder and its full contents."""

    name: str
    content: bytes


def template_dir() -> Path:
    """The templates folder: ``fpik_codegen/templates`` where the package is installed, else
    (a source checkout, an editable install) the repository's ``templates/``."""
    package = Path(__file__).resolve().parent.parent
    installed = package / "templates"
    return installed if installed.is_dir() else package.parent / "templates"


@cache
def environment() -> jinja2.Environment:
    return jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(template_dir())),
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
        autoescape=False,
    )


def render(template: str, output_name: str, **context: Any) -> RenderedFile:
    text = environment().get_template(template).render(generator_version=__version__, **context)
    return RenderedFile(output_name, text.encode("utf-8"))
