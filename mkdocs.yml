# The documentation site: mkdocs build --strict (pip install ".[docs]"); pages under docs/.
site_name: telesar
site_description: >-
  Impedance control of a 7-DOF anthropomorphic slave arm for teleexistence: C++ core,
  MuJoCo simulation, CAN hardware.
docs_dir: docs
site_dir: site
strict: true
exclude_docs: |
  /_griffe/

# Every broken internal link or anchor is a warning, and --strict makes it an error.
validation:
  nav:
    omitted_files: warn
    not_found: warn
    absolute_links: warn
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn

theme:
  name: material
  features:
    - navigation.sections
    - navigation.indexes
    - navigation.top
    - toc.follow
    - content.code.copy
    - search.highlight

markdown_extensions:
  - admonition
  - attr_list
  - def_list
  - footnotes
  - tables
  - toc:
      permalink: true
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.details
  - pymdownx.highlight
  - pymdownx.inlinehilite
  - pymdownx.superfences
  # docs/models.md and docs/bilateral-models.md include the READMEs kept beside the code.
  - pymdownx.snippets:
      base_path: [.]
      check_paths: true
      restrict_base_path: true

extra_javascript:
  - javascripts/mathjax.js
  - https://cdn.jsdelivr.net/npm/mathjax@3/es5/tex-mml-chtml.js

plugins:
  - search
  - mkdocs-jupyter:
      include: ["notebooks/*.ipynb"]
      # The notebooks are stored without outputs; TELESAR_DOCS_EXECUTE=true runs them (~20 s).
      execute: !ENV [TELESAR_DOCS_EXECUTE, false]
      allow_errors: false
      include_source: true
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [python]
          options:
            extensions:
              - docs/_griffe/sphinx_roles.py:SphinxRoles
            docstring_style: google
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            show_signature_annotations: true
            separate_signature: true
            signature_crossrefs: true
            members_order: source
            heading_level: 2
            show_if_no_docstring: true
            merge_init_into_class: true
            # Private members out, and the dunder methods but __call__ (pybind11's __getstate__,
            # __eq__, ...); __init__'s parameters are the class's signature.
            filters: ["!^_[^_]", "!^__(?!call__)"]

nav:
  - Home: index.md
  - Guides:
      - getting-started.md
      - method.md
      - simulation.md
      - arms.md
      - Hardware:
          - hardware.md
          - realtime.md
      - Bilateral and delay:
          - bilateral-guide.md
          - bilateral.md
          - bilateral-models.md
      - cli.md
      - conventions.md
      - cpp.md
      - architecture.md
      - models.md
  - Notebooks:
      - notebooks/01_step_response.ipynb
      - notebooks/02_master_slave.ipynb
      - notebooks/03_run_log.ipynb
      - notebooks/04_bilateral.ipynb
  - Numbers:
      - benchmarks.md
      - metrics.md
  - API reference:
      - api/index.md
      - api/telesar.md
      - api/core.md
      - api/sim.md
      - api/teleop.md
      - api/bilateral.md
      - api/experiments.md
      - api/hw.md
      - api/hw-sim.md
      - api/hw-damiao.md
      - api/logs.md
      - api/viewer.md
      - api/models.md
      - api/bench.md
      - api/commands.md
      - api/tools.md
