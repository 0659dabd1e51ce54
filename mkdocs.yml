# Documentation site: `bash scripts/docs.sh` (pinned tools from
# docs/requirements.txt, `mkdocs build --strict`). The pages are the files of
# docs/ themselves; the API pages are generated from the docstrings of the
# source tree (src/, read statically by griffe: no import, no build needed).
site_name: homodiff
site_description: Real-time numerical differentiation with discretized homogeneous differentiators
docs_dir: docs
exclude_docs: |
  *.py
  requirements.txt
repo_name: homodiff
strict: true
theme:
  name: material
  font: false        # no web fonts: the site works offline
  features:
    - navigation.sections
    - content.code.copy
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            extensions:
              - docs/griffe_docstrings.py:ComposedDocstrings
              - docs/griffe_docstrings.py:SphinxMarkup
            docstring_style: numpy
            show_root_heading: true
            show_root_full_path: true
            show_source: false
            members_order: source
            merge_init_into_class: true
            separate_signature: true
            show_signature_annotations: false
            filters: ["!^_"]
            heading_level: 2
hooks:
  - docs/hooks.py
markdown_extensions:
  - toc:
      permalink: true
  - admonition
  - tables
  - pymdownx.superfences
  - pymdownx.highlight
validation:
  links:
    not_found: warn
    anchors: warn
nav:
  - Home: index.md
  - Getting started:
      - Installation: install.md
      - Quick start: quickstart.md
      - Choosing a method and its gains: choosing.md
      - Tuning the gains: tuning.md
  - Specification and results:
      - Methods: methods.md
      - Results on the simulated benches: results.md
      - Benchmarks: benchmarks.md
      - Benchmarks, offline mode: benchmarks-offline.md
      - Benchmarks, tuner: benchmarks-tuner.md
      - Benchmarks, fleets and Dask: benchmarks-fleet.md
      - Simulators: simulators.md
  - Using homodiff:
      - Command line: cli.md
      - Embedded targets: embedded.md
      - Architecture: architecture.md
      - C API: c-api.md
  - Python API:
      - Batch (differentiate, cascade): api/batch.md
      - Streaming classes: api/streaming.md
      - Arbitrary-order family: api/family.md
      - Reference estimators: api/reference.md
      - Metrics: api/metrics.md
      - Signals: api/signals.md
      - Tuner: api/tune.md
      - Dask arrays and clusters: api/dask.md
