site_name: SphereRoll
site_description: >-
  Gymnasium environments, classical controllers and RL agents for a pendulum-driven spherical
  rolling robot
docs_dir: docs
strict: true

theme:
  name: material
  features:
    - content.code.copy
    - navigation.sections
    - navigation.top
    - toc.follow

nav:
  - Home: index.md
  - Guide:
      - Environments: guide/environments.md
      - Classical baselines: guide/baselines.md
      - Training agents: guide/training.md
      - Tuning and rl-zoo3: guide/tuning.md
      - The 3D robot: guide/robot3d.md
      - Benchmarking your controller: guide/benchmark.md
      - Speed: guide/speed.md
      - Layout and tests: guide/layout.md
  - Background:
      - The model: background/model.md
      - Reproducing the paper: background/reproduction.md
      - How accurate is the decoupled model?: background/decoupling.md
      - The optimal-control limit: background/limit.md
      - Why SAC did not learn, and what fixed it: background/sac.md
      - The evaluation protocol: background/protocol.md
  - Results: results.md
  - API reference:
      - sphere_env: api/sphere_env.md
      - baselines: api/baselines.md
      - agents: api/agents.md
      - studies: api/studies.md
  - Changelog: changelog.md

# The generated folders' files are pages of their own (linked from the text), not in the nav.
not_in_nav: |
  /benchmark/
  /validation/
  /reproduce/
  /follower3d/
  /animation/
  /sac/
  /speed/

validation:
  links:
    absolute_links: warn
    unrecognized_links: warn
    anchors: warn

# Sphinx roles in the docstrings (:class:`X`) shown as plain code
hooks:
  - scripts/mkdocs_hooks.py

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.snippets:
      # docs/ for the generated results, the repository root for CHANGELOG.md, the shipped
      # agents' index and the optimal references
      base_path: [docs, .]
      check_paths: true

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            members_order: source
            merge_init_into_class: true
            separate_signature: true
            show_signature_annotations: false
