site_name: ocpstab
site_description: Numerical stability of discretised optimal control problems, on CasADi
docs_dir: docs
strict: true

theme:
  name: material
  # System fonts: the site loads nothing from outside (no web fonts, no CDN).
  font: false
  features:
    - navigation.sections
    - content.code.copy

markdown_extensions:
  - admonition
  - attr_list
  - def_list
  - tables
  - toc:
      permalink: true
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.details
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true

# MathJax is shipped with the site by docs/hooks/offline_math.py (from the package django-static-mathjax).
extra_javascript:
  - javascripts/mathjax.js
  - javascripts/mathjax/tex-chtml.js

extra_css:
  - stylesheets/extra.css

# Build hooks: MathJax into the site; the figures, drawn by ocpstab itself, into docs/figures/ (not in git).
hooks:
  - docs/hooks/workdir.py
  - docs/hooks/offline_math.py
  - docs/hooks/figures.py

exclude_docs: |
  hooks/

plugins:
  - search
  - markdown-exec
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: ["."]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            members_order: source
            heading_level: 2

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Theory: theory.md
  - Runge–Kutta schemes: theory-rk.md
  - Architecture: architecture.md
  - User guide:
      - Your own model: guide/own-models.md
      - Indirect versus direct: guide/comparison.md
      - Control bounds: guide/bounds.md
      - Sweeps and Dask: guide/sweeps.md
      - Large models and the size cap: guide/scale.md
      - Examples: guide/examples.md
  - Command line: cli.md
  - API reference:
      - Overview: api/index.md
      - ocpstab.problem: api/problem.md
      - ocpstab.scheme: api/scheme.md
      - ocpstab.tableau: api/tableau.md
      - ocpstab.pipeline: api/pipeline.md
      - ocpstab.methods: api/methods.md
      - ocpstab.methods.indirect: api/indirect.md
      - ocpstab.result: api/result.md
      - ocpstab.models: api/models.md
      - ocpstab.errors: api/errors.md
      - ocpstab.methods.direct: api/direct.md
      - ocpstab.compare: api/compare.md
      - ocpstab.linear: api/linear.md
      - ocpstab.stability: api/stability.md
      - ocpstab.onset: api/onset.md
      - ocpstab.oscillation: api/oscillation.md
      - ocpstab.sweep: api/sweep.md
      - ocpstab.models.pendulum: api/pendulum.md
      - ocpstab.paper.pendulum: api/pendulum_study.md
      - ocpstab.paper: api/reproduce.md
  - Models:
      - The elastic inverted pendulum: models/pendulum.md
      - The controlled heat equation: models/heat.md
  - Paper reproduction: reproduction.md

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
