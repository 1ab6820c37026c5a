site_name: easdst
site_description: Energy-aware scheduling of light-harvesting robot swarms - exact models, heuristics, benchmarks.
docs_dir: docs
site_dir: build/site
strict: true
theme:
  name: readthedocs
  navigation_depth: 3

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - The problem (SPEC): problem.md
  - Solvers: solvers/
  - Budgets and reproducibility: budgets.md
  - Benchmark and reports:
      - Formats: benchmark/index.md
      - Configs: benchmark/configs.md
  - ROS 2 export: export.md
  - Adding a solver: adding-a-solver.md
  - Command line: cli.md
  - Results: results/
  - API reference: reference/

plugins:
  - search
  - gen-files:
      scripts:
        - docs/gen_pages.py
  - literate-nav:
      nav_file: SUMMARY.md
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: numpy
            docstring_options:
              warn_missing_types: false
            show_source: false
            show_root_heading: false
            show_root_toc_entry: false
            heading_level: 2
            members_order: source
            filters: ["!^_"]
            merge_init_into_class: true
            show_signature_annotations: true
            separate_signature: true
            show_if_no_docstring: false

markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.superfences
  - pymdownx.highlight:
      use_pygments: true

extra_javascript:
  - javascripts/mathjax.js
  - https://cdn.jsdelivr.net/npm/mathjax@3/es5/tex-mml-chtml.js

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

exclude_docs: |
  gen_pages.py
