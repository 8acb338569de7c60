"""``python -m fpik_codegen ARM.yaml``: the same as ``fpik-gen``."""

import sys

from fpik_codegen.codegen.cli import main

sys.exit(main())
