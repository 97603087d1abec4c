site_name: omniplan
site_description: Time-optimal trajectories for omni-directional robots with N wheels
docs_dir: docs
site_dir: site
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
  - pymdownx.superfences
  - pymdownx.highlight
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            show_if_no_docstring: false
            members_order: source
            merge_init_into_class: true
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Robots and cones: robots.md
  - Fields: fields.md
  - The planner: planner.md
  - Limits: limits.md
  - Re-planning: replanning.md
  - Simulation: simulation.md
  - Outputs: outputs.md
  - The browser editor: serve.md
  - Sweeps and clusters: clusters.md
  - Linear solver: linear-solver.md
  - Architecture: architecture.md
  - The paper: paper.md
  - Performance: performance.md
  - API reference: reference.md
