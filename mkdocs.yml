site_name: stmpc
site_description: Self-triggered model predictive control under signal temporal logic tasks
docs_dir: docs
strict: true
hooks:
  - scripts/mkdocs_hooks.py

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
  palette:
    - scheme: default
      primary: indigo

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
      default_handler: python
      handlers:
        python:
          paths: [python]
          options:
            docstring_style: sphinx
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            heading_level: 2
            members_order: source
            show_signature_annotations: true
            separate_signature: true
            filters: ["!^_"]

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - The task language: task-language.md
  - The scenario format: scenario-format.md
  - How it works: how-it-works.md
  - Plan for the interval: plan-for-interval.md
  - Examples: examples.md
  - Sweeps on a cluster: sweeps.md
  - Python API:
      - api/index.md
      - Scenarios: api/scenarios.md
      - Planning: api/planning.md
      - Closed loop: api/control.md
      - Sets and beliefs: api/reach.md
      - Tasks: api/spec.md
      - Plots: api/plotting.md
      - Experiments: api/experiments.md
  - Reproducing the paper: reproducing.md
  - Performance: performance.md
  - Reliability: reliability.md
  - Julia backend: julia.md
  - Design notes: DESIGN.md
