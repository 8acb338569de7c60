site_name: fpik-codegen
site_description: Robot-arm kinematics and inversion-free fixed-point IK, generated as NumPy, C and CasADi code
repo_url: https://github.com/fpik-codegen/fpik-codegen
docs_dir: docs
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          options:
            show_source: false
            show_root_heading: true
            members_order: source
            docstring_style: sphinx
            filters: ["!^_"]
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
nav:
  - Home: index.md
  - User guide:
      - The arm file: guide/arm-file.md
      - URDF input: guide/urdf.md
      - The command line: guide/cli.md
      - Generated files and their APIs: guide/generated-files.md
      - Solvers and settings: guide/solvers.md
      - The Gauss-Newton method: guide/gauss-newton.md
      - Embedded use: guide/embedded.md
      - Hostile input and limits: hostile-input.md
  - Theory: theory.md
  - API reference: reference.md
  - Architecture: architecture.md
  - Testing: testing.md
  - Performance: performance.md
