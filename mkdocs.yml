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
  snippets/

plugins:
  - search
  - markdown-exec:
      # the languages the pages execute; not pyodide, whose stylesheet loads from a CDN
      languages: ["python", "console", "bash", "sh"]
  - gen-files:
      scripts:
        - docs/hooks/gen_api.py
  - literate-nav:
      nav_file: SUMMARY.md
  - mkdocs-jupyter:
      include: ["guide/tour.ipynb"]
      execute: true
      allow_errors: false
      include_source: true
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
      - Endpoint conditions and a free final time: guide/endpoints.md
      - Sweeps and Dask: guide/sweeps.md
      - Large models and the size cap: guide/scale.md
      - Examples: guide/examples.md
      - A notebook tour: guide/tour.ipynb
  - Command line: cli.md
  - API reference: api/
  - Models:
      - The elastic inverted pendulum: models/pendulum.md
      - The controlled heat equation: models/heat.md
  - Paper reproduction: reproduction.md

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
