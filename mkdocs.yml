# The documentation site: `mkdocs build --strict` (tests/test_docs.py) or `mkdocs serve`
# (the docs extra). The API reference is generated from the docstrings (mkdocstrings); it reads
# the sources through docs/api_src/jacobian_ik/, links to the mapped folders (models/, ...).
site_name: jacobian-ik
site_description: Jacobian-based inverse kinematics of Duleba & Opalka, reproduced and usable
docs_dir: docs
exclude_docs: |
  api_src/
  *.json
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - The solver: solver.md
  - Environments: environments.md
  - Any robot arm: any-robot.md
  - Example arms: arms.md
  - Real arms, the TRAC-IK protocol: real-arms.md
  - Learned method selection: selector.md
  - Benchmarks: benchmarks.md
  - The paper reproduced: reproduction.md
  - Loading files you did not make: security.md
  - Development: development.md
  - API reference:
      - models: api/models.md
      - solvers: api/solvers.md
      - envs: api/envs.md
      - train: api/train.md
markdown_extensions:
  - tables
  - admonition
  - pymdownx.superfences
  - pymdownx.highlight
  - toc:
      permalink: true
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [docs/api_src]
          options:
            docstring_style: google
            show_source: false
            members_order: source
            show_root_heading: true
            heading_level: 2
