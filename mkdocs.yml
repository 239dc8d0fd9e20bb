site_name: niasa
site_description: Ultra-precision point-to-point motion in simulation — servo loop, friction, NIASA.
docs_dir: docs
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - navigation.indexes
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
      default_handler: python
      handlers:
        python:
          paths: [python]
          options:
            extensions:
              - scripts/griffe_sphinx_roles.py:SphinxRoles
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            members_order: source
            merge_init_into_class: true
            show_signature_annotations: false
            separate_signature: true
            filters: ["!^_"]

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn

# New capabilities slot in: a concept page under concepts/, a task under how-to/, and a
# reference page under reference/ (one `::: niasa.<module>` block each).
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Concepts:
      - concepts/index.md
      - Units: concepts/units.md
      - The discrete PID and NIASA: concepts/control-laws.md
      - The plant and its friction models: concepts/plant-and-friction.md
      - Timing and delay: concepts/timing.md
  - How-to guides:
      - how-to/index.md
      - Identify your stage from a log: how-to/identify-from-log.md
      - Tune NIASA by hand with campaigns: how-to/tune-niasa.md
      - Tune NIASA for my stage: how-to/tune-for-my-stage.md
      - Compare compensators: how-to/compare-compensators.md
      - Run a campaign on a Dask cluster: how-to/dask-cluster.md
      - Use the command line: how-to/command-line.md
      - Stage and controller files: how-to/stage-files.md
      - On a real drive: how-to/on-a-real-drive.md
      - Bring your own controller: how-to/bring-your-own-controller.md
  - The reproduction report: report.md
  - API reference:
      - reference/index.md
      - Stage and friction: reference/stage.md
      - Controllers: reference/control.md
      - Simulation: reference/simulation.md
      - Campaigns and shoot-outs: reference/campaigns.md
      - Loop transmissions: reference/frequency.md
      - Profiles, tunings, variation, metrics: reference/helpers.md
      - Identification: reference/identify.md
      - Logs (io): reference/io.md
      - Reproduction: reference/reproduce.md
      - Export to a drive: reference/export.md
      - Units and errors: reference/units-errors.md
