site_name: flagella
site_description: From high-speed microscopy of beating flagella to physics
repo_name: flagella
docs_dir: docs
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
nav:
  - Home: index.md
  - Python API:
      - The pipeline: api/index.md
      - Workflow steps: api/workflow.md
      - Lower layers: api/lower.md
  - Notebooks: notebooks.md
  - Input formats: formats.md
  - Running on a cluster: cluster.md
  - Equations and methods:
      - Architecture and conventions: architecture.md
      - Analysis: analysis.md
      - Theory: theory.md
      - Simulation: simulation.md
      - Simulation numbers: simulation_numbers.md
      - Tracking: tracking.md
      - Fitting: fitting.md
      - Free swimmers and 3D cells: free_swimming.md
      - Hydrodynamics beyond RFT: hydrodynamics.md
      - napari plugin: napari.md
      - Benchmarks: benchmarks.md
  - How to cite: cite.md
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            members_order: source
            heading_level: 2
            merge_init_into_class: true
            show_if_no_docstring: false
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight
  - pymdownx.snippets:
      base_path: [.]
      check_paths: true
exclude_docs: |
  *.json
