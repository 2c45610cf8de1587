site_name: shiphandling
site_description: Human-in-the-loop ship handling simulator after Hasegawa (1982)
docs_dir: docs
site_dir: site
strict: true
theme:
  name: mkdocs
hooks:
  - docs/gen_reference.py
exclude_docs: |
  gen_reference.py
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
nav:
  - Home: index.md
  - The helm station: station.md
  - Ships and seas: ships-and-seas.md
  - Trials and logs: trials.md
  - Logs from elsewhere: foreign-logs.md
  - Analysis: analysis.md
  - Export and notebook: export.md
  - Allowable limits: limits.md
  - Participant models: prediction.md
  - Autopilot: autopilot.md
  - DP and allocation: dp.md
  - Maneuvers: maneuvers.md
  - Reference:
      - Commands: reference/cli.md
      - Data dictionary: reference/data-dictionary.md
  - Benchmarks: benchmarks.md
  - Development: development.md
  - Dependencies: dependencies.md
  - Changes: changes.md
